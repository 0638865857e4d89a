"""Destination pads, the dispatch queue, plans and their application.

``apply`` creates every delivery of a plan in one transaction or none: each
vehicle must still be available (checked with a conditional update, so an
admin's maintenance racing the apply either lands first and refuses the
apply, or waits for it) and each parcel still queued.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

from sqlalchemy import func, select, update
from sqlalchemy.ext.asyncio import AsyncSession

from skydrop_contracts.enums import DeliveryStatus
from skydrop_contracts.link import LandingSettings

from ..config import Settings
from ..dispatch import planner
from ..errors import Conflict, Invalid
from ..models import Delivery, OpsStatus, Pad, Parcel, Vehicle, utc_now
from ..schemas.dispatch import AssignmentIn, PadCreate
from . import audit, deliveries, fleet, parcels
from .audit import Actor

#: A vehicle with one of these deliveries is busy: dispatch never gives it another.
_HOLDS_VEHICLE = (DeliveryStatus.PLANNED, *deliveries.UNDER_WAY)


async def create_pad(session: AsyncSession, actor: Actor, data: PadCreate) -> Pad:
    taken = await session.scalar(select(Pad.id).where(func.lower(Pad.name) == data.name.lower()))
    if taken is not None:
        raise Conflict(f"a pad named {data.name!r} exists (id {taken})")
    pad = Pad(
        name=data.name,
        lat=data.position.lat,
        lon=data.position.lon,
        alt_amsl=data.position.alt_amsl,
        has_marker=data.has_marker,
    )
    session.add(pad)
    await session.flush()
    audit.record(session, actor, "pad.create", "pad", pad.id, name=pad.name)
    await session.commit()
    return pad


async def list_pads(session: AsyncSession) -> Sequence[Pad]:
    return (await session.scalars(select(Pad).order_by(Pad.name))).all()


async def queue(session: AsyncSession) -> list[tuple[Parcel, Pad]]:
    """Parcels waiting for a vehicle, with their destination pads, by priority then age."""
    rows = await session.execute(
        select(Parcel, Pad)
        .join(Pad, Parcel.destination_pad_id == Pad.id)
        .where(Parcel.status.in_(parcels.DISPATCHABLE))
        .order_by(Parcel.priority.desc(), Parcel.created_at, Parcel.id)
    )
    return [(parcel, pad) for parcel, pad in rows.all()]


@dataclass(frozen=True, slots=True)
class Fleet:
    candidates: list[planner.Candidate]
    #: Why the other vehicles are left out, e.g. {"in maintenance": 2}.
    left_out: Counter[str]


async def free_vehicles(session: AsyncSession, settings: Settings) -> Fleet:
    vehicles = (await session.scalars(select(Vehicle).order_by(Vehicle.id))).all()
    await fleet.refresh(session, settings, vehicles)
    holding = set(
        await session.scalars(
            select(Delivery.vehicle_id).where(Delivery.status.in_(_HOLDS_VEHICLE)).distinct()
        )
    )
    candidates, left_out = [], Counter[str]()
    for vehicle in vehicles:
        if vehicle.disabled:
            left_out["disabled"] += 1
        elif vehicle.ops_status is not OpsStatus.AVAILABLE:
            left_out[vehicle.ops_status.value.replace("_", " ")] += 1
        elif vehicle.id in holding:
            left_out["with a planned delivery"] += 1
        else:
            candidates.append(
                planner.Candidate(
                    vehicle_id=vehicle.id,
                    name=vehicle.name,
                    home=vehicle.home,
                    max_payload_kg=vehicle.max_payload_kg,
                    envelope=deliveries.envelope_of(vehicle, settings),
                    battery_pct=vehicle.battery_pct,
                )
            )
    return Fleet(candidates, left_out)


@dataclass(frozen=True, slots=True)
class PlanResult:
    plan: planner.Plan
    parcels: dict[int, Parcel]
    pads: dict[int, Pad]
    vehicles: dict[int, planner.Candidate]


async def make_plan(
    session: AsyncSession, settings: Settings, parcel_ids: Sequence[int] | None
) -> PlanResult:
    queued = await queue(session)
    if parcel_ids is not None:
        wanted = set(parcel_ids)
        found = {parcel.id for parcel, _ in queued}
        missing = sorted(wanted - found)
        if missing:
            raise Invalid(
                f"parcel(s) {', '.join(map(str, missing))} are not queued: a registered parcel "
                "with a destination pad is",
                parcel_ids=missing,
            )
        queued = [(parcel, pad) for parcel, pad in queued if parcel.id in wanted]
    available = await free_vehicles(session, settings)
    result = planner.plan(
        [
            planner.QueuedParcel(
                parcel_id=parcel.id,
                tracking_code=parcel.tracking_code,
                weight_kg=parcel.weight_kg,
                priority=parcel.priority,
                created_at=parcel.created_at,
                pad_name=pad.name,
                destination=pad.position,
            )
            for parcel, pad in queued
        ],
        available.candidates,
        settings.dispatch_cruise_height_m,
    )
    if not available.candidates and available.left_out:
        why = (
            "no vehicle is available ("
            + ", ".join(f"{count} {what}" for what, count in sorted(available.left_out.items()))
            + ")"
        )
        result = planner.Plan([], [planner.Unplaced(u.parcel_id, why) for u in result.unplaced])
    return PlanResult(
        plan=result,
        parcels={parcel.id: parcel for parcel, _ in queued},
        pads={pad.id: pad for _, pad in queued},
        vehicles={c.vehicle_id: c for c in available.candidates},
    )


async def _claim(session: AsyncSession, vehicle_id: int) -> None:
    """Refuse unless the vehicle is available and free; holds its row until the commit."""
    claimed = await session.execute(
        update(Vehicle)
        .where(
            Vehicle.id == vehicle_id,
            Vehicle.ops_status == OpsStatus.AVAILABLE,
            Vehicle.disabled.is_(False),
        )
        .values(updated_at=utc_now())
        .execution_options(synchronize_session=False)
    )
    vehicle = await session.get(Vehicle, vehicle_id, populate_existing=True)
    if vehicle is None:
        raise Invalid(f"vehicle {vehicle_id} does not exist", vehicle_id=vehicle_id)
    if claimed.rowcount != 1:  # type: ignore[attr-defined]
        reason = fleet.start_refusal(vehicle) or f"vehicle {vehicle.name!r} is not available"
        raise Conflict(f"{reason}; plan again", vehicle_id=vehicle_id)
    busy = await session.scalar(
        select(Delivery.id).where(
            Delivery.vehicle_id == vehicle_id, Delivery.status.in_(_HOLDS_VEHICLE)
        )
    )
    if busy is not None:
        raise Conflict(
            f"vehicle {vehicle.name!r} already has delivery {busy}; plan again",
            vehicle_id=vehicle_id,
        )


async def apply(
    session: AsyncSession, settings: Settings, actor: Actor, assignments: Sequence[AssignmentIn]
) -> list[Delivery]:
    """Plan a delivery for each (parcel, vehicle) of a proposal; all of them or none."""
    for what, ids in (
        ("parcel", [a.parcel_id for a in assignments]),
        ("vehicle", [a.vehicle_id for a in assignments]),
    ):
        twice = sorted(i for i, n in Counter(ids).items() if n > 1)
        if twice:
            raise Invalid(f"{what} {twice[0]} appears twice; one delivery per {what}")
    vehicles = (
        await session.scalars(
            select(Vehicle).where(Vehicle.id.in_([a.vehicle_id for a in assignments]))
        )
    ).all()
    await fleet.refresh(session, settings, vehicles)
    created: list[Delivery] = []
    try:
        for item in assignments:
            await _claim(session, item.vehicle_id)
            vehicle = await session.get_one(Vehicle, item.vehicle_id)
            parcel = await session.get(Parcel, item.parcel_id)
            if parcel is None:
                raise Invalid(f"parcel {item.parcel_id} does not exist", parcel_id=item.parcel_id)
            pad = (
                await session.get(Pad, parcel.destination_pad_id)
                if parcel.destination_pad_id
                else None
            )
            if pad is None:
                raise Invalid(
                    f"parcel {parcel.tracking_code} has no destination pad", parcel_id=parcel.id
                )
            points = planner.route(vehicle.home, pad.position, settings.dispatch_cruise_height_m)
            landing = LandingSettings(use_vision=pad.has_marker)
            delivery = await deliveries.add_delivery(
                session, settings, actor,
                parcel_id=parcel.id, vehicle_id=vehicle.id, points=points, landing=landing,
            )  # fmt: skip
            created.append(delivery)
    except Exception:
        await session.rollback()
        raise
    audit.record(
        session, actor, "dispatch.apply", "dispatch", None,
        deliveries=[d.id for d in created],
    )  # fmt: skip
    await session.commit()
    return created
