"""What an agent reports, stored once: events (moving the delivery on) and camera snapshots.

The agent resends an event until it is acked, possibly over a new connection
to another GCS process, so storing is idempotent on the event's id: the first
copy is stored (and moves the delivery's status), later copies are only acked.
"""

from __future__ import annotations

import base64
import binascii
from dataclasses import dataclass
from datetime import datetime

import structlog
from sqlalchemy import delete, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.ext.asyncio import AsyncSession

from skydrop_contracts.enums import ENDED_DELIVERY_STATUSES
from skydrop_contracts.link import Event, Snapshot

from ..errors import Invalid, NotFound
from ..models import CameraSnapshot, Delivery, DeliveryEvent, OpsStatus
from . import audit, fleet
from .audit import Actor
from .delivery_progress import apply_event

log = structlog.get_logger(__name__)

_JPEG_MAGIC = b"\xff\xd8\xff"


@dataclass(frozen=True, slots=True)
class RecordedEvent:
    event: DeliveryEvent
    #: The event's delivery (when it is this vehicle's), with its parcel loaded.
    delivery: Delivery | None
    status_changed: bool


async def own_delivery(
    session: AsyncSession, vehicle_id: int, delivery_id: int | None
) -> Delivery | None:
    """The delivery if it exists and is flown by this vehicle; an agent never touches another's."""
    if delivery_id is None:
        return None
    delivery = await session.get(Delivery, delivery_id)
    if delivery is None or delivery.vehicle_id != vehicle_id:
        log.warning("agent_names_foreign_delivery", vehicle_id=vehicle_id, delivery_id=delivery_id)
        return None
    return delivery


async def record_event(
    session: AsyncSession, vehicle_id: int, event: Event, received_at: datetime
) -> RecordedEvent | None:
    """Store the event and apply it to its delivery; None if this event id is already stored."""
    if (
        await session.scalar(select(DeliveryEvent.id).where(DeliveryEvent.event_id == event.id))
        is not None
    ):
        return None
    delivery = await own_delivery(session, vehicle_id, event.delivery_id)
    row = DeliveryEvent(
        event_id=event.id,
        vehicle_id=vehicle_id,
        delivery_id=delivery.id if delivery else None,
        seq=event.seq,
        kind=event.kind,
        agent_state=event.state,
        message=event.message,
        body=event.body,
        ts=event.ts,
        received_at=received_at,
    )
    session.add(row)
    changed = False
    if delivery is not None:
        before = (delivery.status, delivery.parcel.status)
        changed = apply_event(
            delivery, event.kind, event.state, event.body, event.message, received_at
        )
        if changed:
            audit.record(
                session, Actor.vehicle(vehicle_id), "delivery.progress", "delivery", delivery.id,
                event_id=event.id, agent_state=event.state.value,
                status=[before[0].value, delivery.status.value],
                parcel_status=[before[1].value, delivery.parcel.status.value],
            )  # fmt: skip
            if delivery.status in ENDED_DELIVERY_STATUSES:
                fleet.set_status(
                    session, Actor.vehicle(vehicle_id), delivery.vehicle, OpsStatus.TURNAROUND
                )
    try:
        await session.commit()
    except IntegrityError:
        # The same event, stored a moment ago through another connection.
        await session.rollback()
        return None
    return RecordedEvent(row, delivery, changed)


async def record_snapshot(
    session: AsyncSession, vehicle_id: int, snapshot: Snapshot, received_at: datetime
) -> CameraSnapshot | None:
    """Store a snapshot, replacing the previous one of the same vehicle, delivery and reason.

    None if this message id is stored already; raises ``Invalid`` for an image that is not a JPEG.
    """
    try:
        jpeg = base64.b64decode(snapshot.jpeg_base64, validate=True)
    except (binascii.Error, ValueError):
        raise Invalid("snapshot jpeg_base64 is not valid base64") from None
    if not jpeg.startswith(_JPEG_MAGIC):
        raise Invalid("snapshot is not a JPEG image")
    if await session.scalar(
        select(CameraSnapshot.id).where(CameraSnapshot.message_id == snapshot.id)
    ):
        return None
    delivery = await own_delivery(session, vehicle_id, snapshot.delivery_id)
    delivery_id = delivery.id if delivery else None
    await session.execute(
        delete(CameraSnapshot).where(
            CameraSnapshot.vehicle_id == vehicle_id,
            CameraSnapshot.delivery_id.is_(None)
            if delivery_id is None
            else CameraSnapshot.delivery_id == delivery_id,
            CameraSnapshot.reason == snapshot.reason,
        )
    )
    row = CameraSnapshot(
        message_id=snapshot.id,
        vehicle_id=vehicle_id,
        delivery_id=delivery_id,
        reason=snapshot.reason,
        width=snapshot.width,
        height=snapshot.height,
        detection_box_px=list(snapshot.detection_box_px) if snapshot.detection_box_px else None,
        detection_score=snapshot.detection_score,
        jpeg=jpeg,
        taken_at=snapshot.ts,
        received_at=received_at,
    )
    session.add(row)
    try:
        await session.commit()
    except IntegrityError:
        await session.rollback()
        return None
    return row


async def latest_snapshot(
    session: AsyncSession, *, vehicle_id: int | None = None, delivery_id: int | None = None
) -> CameraSnapshot:
    """The newest snapshot of a vehicle or of a delivery (its delivery confirmation first)."""
    query = select(CameraSnapshot)
    if vehicle_id is not None:
        query = query.where(CameraSnapshot.vehicle_id == vehicle_id)
    if delivery_id is not None:
        query = query.where(CameraSnapshot.delivery_id == delivery_id).order_by(
            (CameraSnapshot.reason == "delivery_confirmation").desc()
        )
    found = (
        await session.scalars(query.order_by(CameraSnapshot.received_at.desc()).limit(1))
    ).first()
    if found is None:
        what = f"delivery {delivery_id}" if delivery_id is not None else f"vehicle {vehicle_id}"
        raise NotFound(f"no camera snapshot of {what} yet")
    return found
