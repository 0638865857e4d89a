"""Parcels: registration, search, changes and cancellation."""

from __future__ import annotations

import secrets
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime

from sqlalchemy import or_, select
from sqlalchemy.ext.asyncio import AsyncSession

from skydrop_contracts.enums import DeliveryStatus, ParcelStatus

from ..config import Settings
from ..errors import Conflict, Invalid, NotFound
from ..models import Delivery, Pad, Parcel, utc_now
from ..schemas.parcels import ParcelCreate, ParcelUpdate
from . import audit
from .audit import Actor
from .paging import paginate
from .state import transition

#: Parcels that can still be changed or cancelled: not in the air and not finished.
EDITABLE = (ParcelStatus.REGISTERED, ParcelStatus.ASSIGNED, ParcelStatus.RETURNED)
#: Parcels that may be given to a new delivery.
DISPATCHABLE = (ParcelStatus.REGISTERED, ParcelStatus.RETURNED)

_CODE_ALPHABET = "ABCDEFGHJKLMNPQRSTUVWXYZ23456789"  # no 0/O, 1/I: read over the phone


def _new_tracking_code() -> str:
    return "SD-" + "".join(secrets.choice(_CODE_ALPHABET) for _ in range(10))


@dataclass(frozen=True, slots=True)
class ParcelFilter:
    status: Sequence[ParcelStatus] = ()
    #: Case-insensitive text in the tracking code, recipient name or address.
    text: str | None = None
    created_from: datetime | None = None
    created_to: datetime | None = None


async def get_parcel(session: AsyncSession, parcel_id: int) -> Parcel:
    parcel = await session.get(Parcel, parcel_id)
    if parcel is None:
        raise NotFound(f"parcel {parcel_id} does not exist")
    return parcel


def _like(text: str) -> str:
    escaped = text.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_")
    return f"%{escaped}%"


async def list_parcels(
    session: AsyncSession, where: ParcelFilter, limit: int, offset: int
) -> tuple[Sequence[Parcel], int]:
    query = select(Parcel).order_by(Parcel.created_at.desc(), Parcel.id.desc())
    if where.status:
        query = query.where(Parcel.status.in_(where.status))
    if where.text:
        pattern = _like(where.text)
        query = query.where(
            or_(
                Parcel.tracking_code.ilike(pattern, escape="\\"),
                Parcel.recipient_name.ilike(pattern, escape="\\"),
                Parcel.recipient_address.ilike(pattern, escape="\\"),
            )
        )
    if where.created_from is not None:
        query = query.where(Parcel.created_at >= where.created_from)
    if where.created_to is not None:
        query = query.where(Parcel.created_at < where.created_to)
    return await paginate(session, query, limit, offset)


def _check_weight(settings: Settings, weight_kg: float) -> None:
    if weight_kg > settings.max_parcel_weight_kg:
        raise Invalid(
            f"a parcel of {weight_kg:g} kg is over the {settings.max_parcel_weight_kg:g} kg payload limit"
        )


async def _check_pad(session: AsyncSession, pad_id: int | None) -> None:
    if pad_id is not None and await session.get(Pad, pad_id) is None:
        raise Invalid(f"pad {pad_id} does not exist", field="destination_pad_id")


async def create_parcel(
    session: AsyncSession, settings: Settings, actor: Actor, data: ParcelCreate
) -> Parcel:
    _check_weight(settings, data.weight_kg)
    await _check_pad(session, data.destination_pad_id)
    code = _new_tracking_code()
    while (
        await session.scalars(select(Parcel.id).where(Parcel.tracking_code == code))
    ).first() is not None:
        code = _new_tracking_code()
    parcel = Parcel(tracking_code=code, created_by_id=actor.user_id, **data.model_dump())
    session.add(parcel)
    await session.flush()
    audit.record(session, actor, "parcel.create", "parcel", parcel.id, tracking_code=code)
    await session.commit()
    return parcel


async def planned_delivery(session: AsyncSession, parcel_id: int) -> Delivery | None:
    query = select(Delivery).where(
        Delivery.parcel_id == parcel_id, Delivery.status == DeliveryStatus.PLANNED
    )
    return (await session.scalars(query)).first()


_DIMENSIONS = ("length_m", "width_m", "height_m")


async def _editable(session: AsyncSession, parcel: Parcel, verb: str) -> Delivery | None:
    """Refuse unless the parcel is on the ground and not on a delivery under way; returns its planned delivery."""
    if parcel.status not in EDITABLE:
        raise Conflict(
            f"parcel {parcel.tracking_code} is {parcel.status.value} and cannot be {verb}"
        )
    delivery = await planned_delivery(session, parcel.id)
    if delivery is None and parcel.status is ParcelStatus.ASSIGNED:
        raise Conflict(
            f"parcel {parcel.tracking_code} is on a delivery under way and cannot be {verb}"
        )
    return delivery


async def update_parcel(
    session: AsyncSession, settings: Settings, actor: Actor, parcel_id: int, data: ParcelUpdate
) -> Parcel:
    parcel = await get_parcel(session, parcel_id)
    delivery = await _editable(session, parcel, "changed")
    changes = data.model_dump(exclude_unset=True)
    emptied = sorted(
        name
        for name, value in changes.items()
        if value is None and name not in (*_DIMENSIONS, "destination_pad_id")
    )
    if emptied:
        raise Invalid(f"these fields cannot be emptied: {', '.join(emptied)}")
    if "destination_pad_id" in changes:
        await _check_pad(session, changes["destination_pad_id"])
        if delivery is not None and changes["destination_pad_id"] != parcel.destination_pad_id:
            # The planned route ends on the old pad: a new pad is a new plan, not an edit.
            raise Conflict(
                f"parcel {parcel.tracking_code} is planned on delivery {delivery.id}, whose route "
                "ends at its pad now; cancel that delivery to send it to another pad"
            )
    weight = changes.get("weight_kg")
    if weight is not None:
        _check_weight(settings, weight)
        if delivery is not None and weight > delivery.vehicle.max_payload_kg:
            raise Invalid(
                f"{weight:g} kg is over the {delivery.vehicle.max_payload_kg:g} kg payload of "
                f"vehicle {delivery.vehicle.name!r} planned for delivery {delivery.id}"
            )
    changed = [name for name, value in changes.items() if getattr(parcel, name) != value]
    for name in changed:
        setattr(parcel, name, changes[name])
    audit.record(session, actor, "parcel.update", "parcel", parcel.id, changed=changed)
    await session.commit()
    return parcel


async def set_status(
    session: AsyncSession, parcel: Parcel, status: ParcelStatus, *, expect: Sequence[ParcelStatus]
) -> None:
    await transition(session, parcel, status, expect=expect, what=f"parcel {parcel.tracking_code}")


async def cancel_parcel(session: AsyncSession, actor: Actor, parcel_id: int) -> Parcel:
    """Cancel a parcel that is not in the air; its planned delivery, if any, is cancelled with it."""
    parcel = await get_parcel(session, parcel_id)
    delivery = await _editable(session, parcel, "cancelled")
    if delivery is not None:
        await transition(
            session,
            delivery,
            DeliveryStatus.CANCELLED,
            expect=(DeliveryStatus.PLANNED,),
            what=f"delivery {delivery.id}",
            ended_at=utc_now(),
            result="cancelled with its parcel",
        )
        audit.record(
            session, actor, "delivery.cancel", "delivery", delivery.id, reason="parcel cancelled"
        )
    await set_status(session, parcel, ParcelStatus.CANCELLED, expect=EDITABLE)
    audit.record(session, actor, "parcel.cancel", "parcel", parcel.id)
    await session.commit()
    return parcel
