"""The fleet's operational status: available, in flight, turnaround after a landing, maintenance.

The status is stored and each change is audited. ``in_flight`` is set when a
delivery starts; ``turnaround`` when it ends; a vehicle in turnaround becomes
``available`` again once ``turnaround_s`` has passed since it landed, or as soon
as it reports a battery of at least ``turnaround_battery_pct`` after landing (a
swapped pack). That last step is taken when the fleet is read (``refresh``), so
no timer is needed and every process agrees.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession

from skydrop_contracts.enums import DeliveryStatus

from ..config import Settings
from ..errors import Conflict
from ..models import Delivery, OpsStatus, Vehicle, utc_now
from ..schemas.vehicles import OpsStatusUpdate
from . import audit
from .audit import SYSTEM, Actor
from .deliveries import UNDER_WAY
from .vehicles import get_vehicle


def set_status(
    session: AsyncSession, actor: Actor, vehicle: Vehicle, status: OpsStatus, reason: str = ""
) -> None:
    """Move the vehicle to ``status`` (audited, committed by the caller); nothing if it is there."""
    if vehicle.ops_status is status and vehicle.ops_reason == reason:
        return
    audit.record(
        session, actor, "vehicle.ops_status", "vehicle", vehicle.id,
        status=[vehicle.ops_status.value, status.value], reason=reason,
    )  # fmt: skip
    vehicle.ops_status = status
    vehicle.ops_reason = reason
    vehicle.ops_changed_at = utc_now()


def turnaround_over(vehicle: Vehicle, settings: Settings, now: datetime) -> bool:
    if vehicle.ops_status is not OpsStatus.TURNAROUND:
        return False
    if now - vehicle.ops_changed_at >= timedelta(seconds=settings.turnaround_s):
        return True
    charged = (
        vehicle.battery_pct is not None and vehicle.battery_pct >= settings.turnaround_battery_pct
    )
    reported_since = (
        vehicle.last_seen_at is not None and vehicle.last_seen_at > vehicle.ops_changed_at
    )
    return charged and reported_since


async def refresh(
    session: AsyncSession,
    settings: Settings,
    vehicles: Sequence[Vehicle],
    now: datetime | None = None,
) -> None:
    """End the turnarounds that are over (committed here when any is)."""
    now = now or utc_now()
    over = [v for v in vehicles if turnaround_over(v, settings, now)]
    for vehicle in over:
        set_status(session, SYSTEM, vehicle, OpsStatus.AVAILABLE)
    if over:
        await session.commit()


def start_refusal(vehicle: Vehicle) -> str | None:
    """Why no delivery may start on the vehicle now, or None."""
    if vehicle.disabled:
        return f"vehicle {vehicle.name!r} is disabled"
    if vehicle.ops_status is OpsStatus.MAINTENANCE:
        return f"vehicle {vehicle.name!r} is in maintenance ({vehicle.ops_reason})"
    if vehicle.ops_status is OpsStatus.TURNAROUND:
        return f"vehicle {vehicle.name!r} is in turnaround since {vehicle.ops_changed_at:%H:%M:%S} UTC (battery swap or charge)"
    if vehicle.ops_status is OpsStatus.IN_FLIGHT:
        return f"vehicle {vehicle.name!r} is in flight"
    return None


async def update_status(
    session: AsyncSession, settings: Settings, actor: Actor, vehicle_id: int, data: OpsStatusUpdate
) -> Vehicle:
    """An admin puts a vehicle into maintenance (with a reason) or takes it out."""
    vehicle = await get_vehicle(session, vehicle_id)
    await refresh(session, settings, [vehicle])
    flying = await session.scalar(
        select(Delivery.id).where(Delivery.vehicle_id == vehicle.id, Delivery.status.in_(UNDER_WAY))
    )
    if flying is not None:
        raise Conflict(
            f"vehicle {vehicle.name!r} is flying delivery {flying}; change its status after it lands"
        )
    if data.status is OpsStatus.MAINTENANCE:
        set_status(session, actor, vehicle, OpsStatus.MAINTENANCE, data.reason)
    elif vehicle.ops_status is OpsStatus.MAINTENANCE or vehicle.ops_status is OpsStatus.IN_FLIGHT:
        # in_flight without a delivery under way: the delivery ended while the link was down.
        set_status(session, actor, vehicle, OpsStatus.AVAILABLE)
    await session.commit()
    return vehicle


@dataclass(frozen=True, slots=True)
class FleetEntry:
    vehicle: Vehicle
    #: The delivery it flies, or else its next planned one.
    delivery: Delivery | None


async def fleet(session: AsyncSession, settings: Settings) -> list[FleetEntry]:
    """Every vehicle with its current delivery, by name."""
    vehicles = (await session.scalars(select(Vehicle).order_by(Vehicle.name))).all()
    await refresh(session, settings, vehicles)
    current = (
        await session.scalars(
            select(Delivery)
            .where(Delivery.status.in_((*UNDER_WAY, DeliveryStatus.PLANNED)))
            .order_by(Delivery.created_at)
        )
    ).all()
    by_vehicle: dict[int, Delivery] = {}
    for delivery in current:
        held = by_vehicle.get(delivery.vehicle_id)
        if held is None or (held.status not in UNDER_WAY and delivery.status in UNDER_WAY):
            by_vehicle[delivery.vehicle_id] = delivery
    return [FleetEntry(v, by_vehicle.get(v.id)) for v in vehicles]


def progress_of(delivery: Delivery, now: datetime | None = None) -> float:
    """Share of the estimate flown: the time since the start over the estimated flight time."""
    if delivery.started_at is None or delivery.estimated_flight_time_s <= 0:
        return 0.0
    elapsed = ((now or utc_now()) - delivery.started_at).total_seconds()
    return max(0.0, min(1.0, elapsed / delivery.estimated_flight_time_s))
