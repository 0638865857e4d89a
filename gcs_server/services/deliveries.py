"""Deliveries: planning a route for a parcel and a vehicle, finding them, reading their history."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession
from sqlalchemy.orm import selectinload

from skydrop_contracts.enums import DeliveryStatus, ParcelStatus
from skydrop_contracts.geo import GeoPoint
from skydrop_contracts.link import LandingSettings

from ..config import Settings
from ..errors import Conflict, Invalid, NotFound
from ..flightplan.validation import (
    FlightEnvelope,
    RouteError,
    RouteEstimate,
    RouteLimits,
    check_route,
)
from ..models import Delivery, DeliveryPoint, Parcel, TrackPoint, Vehicle, utc_now
from . import airspace, audit, parcels
from .audit import Actor
from .paging import paginate
from .state import transition

#: A delivery whose vehicle may be in the air.
UNDER_WAY = (DeliveryStatus.STARTING, DeliveryStatus.IN_FLIGHT, DeliveryStatus.RETURNING)


@dataclass(frozen=True, slots=True)
class DeliveryFilter:
    status: Sequence[DeliveryStatus] = ()
    vehicle_id: int | None = None
    parcel_id: int | None = None
    created_from: datetime | None = None
    created_to: datetime | None = None


def envelope_of(vehicle: Vehicle, settings: Settings) -> FlightEnvelope:
    return FlightEnvelope(
        flight_time_s=vehicle.flight_time_s,
        cruise_speed_m_s=vehicle.cruise_speed_m_s,
        climb_speed_m_s=vehicle.climb_speed_m_s,
        descent_speed_m_s=vehicle.descent_speed_m_s,
        battery_reserve_pct=vehicle.battery_reserve_pct,
        landing_allowance_s=settings.landing_allowance_s,
    )


def check_route_for(
    points: Sequence[GeoPoint], vehicle: Vehicle, settings: Settings
) -> RouteEstimate:
    """The route rules for this vehicle, as a 422 naming the point at fault."""
    try:
        return check_route(
            points, RouteLimits.from_settings(settings), envelope_of(vehicle, settings)
        )
    except RouteError as exc:
        raise Invalid(exc.message, point_index=exc.index) from None


async def get_delivery(session: AsyncSession, delivery_id: int) -> Delivery:
    delivery = await session.get(Delivery, delivery_id)
    if delivery is None:
        raise NotFound(f"delivery {delivery_id} does not exist")
    return delivery


async def get_detail(session: AsyncSession, delivery_id: int) -> Delivery:
    """A delivery with its events, commands and flown track loaded."""
    query = (
        select(Delivery)
        .where(Delivery.id == delivery_id)
        .options(
            selectinload(Delivery.events),
            selectinload(Delivery.commands),
            selectinload(Delivery.track),
        )
    )
    delivery = (await session.scalars(query)).one_or_none()
    if delivery is None:
        raise NotFound(f"delivery {delivery_id} does not exist")
    return delivery


async def list_deliveries(
    session: AsyncSession, where: DeliveryFilter, limit: int, offset: int
) -> tuple[Sequence[Delivery], int]:
    query = select(Delivery).order_by(Delivery.created_at.desc(), Delivery.id.desc())
    if where.status:
        query = query.where(Delivery.status.in_(where.status))
    if where.vehicle_id is not None:
        query = query.where(Delivery.vehicle_id == where.vehicle_id)
    if where.parcel_id is not None:
        query = query.where(Delivery.parcel_id == where.parcel_id)
    if where.created_from is not None:
        query = query.where(Delivery.created_at >= where.created_from)
    if where.created_to is not None:
        query = query.where(Delivery.created_at < where.created_to)
    return await paginate(session, query, limit, offset)


async def create_delivery(
    session: AsyncSession,
    settings: Settings,
    actor: Actor,
    *,
    parcel_id: int,
    vehicle_id: int,
    points: Sequence[GeoPoint],
    landing: LandingSettings,
) -> Delivery:
    delivery = await add_delivery(
        session,
        settings,
        actor,
        parcel_id=parcel_id,
        vehicle_id=vehicle_id,
        points=points,
        landing=landing,
    )
    await session.commit()
    return delivery


async def add_delivery(
    session: AsyncSession,
    settings: Settings,
    actor: Actor,
    *,
    parcel_id: int,
    vehicle_id: int,
    points: Sequence[GeoPoint],
    landing: LandingSettings,
) -> Delivery:
    """``create_delivery`` without the commit: dispatch adds several in one transaction."""
    parcel = await session.get(Parcel, parcel_id)
    if parcel is None:
        raise Invalid(f"parcel {parcel_id} does not exist", field="parcel_id")
    vehicle = await session.get(Vehicle, vehicle_id)
    if vehicle is None:
        raise Invalid(f"vehicle {vehicle_id} does not exist", field="vehicle_id")
    if vehicle.disabled:
        raise Conflict(f"vehicle {vehicle.name!r} is disabled")
    if parcel.status not in parcels.DISPATCHABLE:
        raise Conflict(
            f"parcel {parcel.tracking_code} is {parcel.status.value}; only registered or returned parcels can be sent"
        )
    if parcel.weight_kg > vehicle.max_payload_kg:
        raise Invalid(
            f"parcel {parcel.tracking_code} weighs {parcel.weight_kg:g} kg; "
            f"vehicle {vehicle.name!r} carries at most {vehicle.max_payload_kg:g} kg"
        )
    estimate = check_route_for(points, vehicle, settings)
    await airspace.check_route(session, settings, points, envelope_of(vehicle, settings))
    delivery = Delivery(
        parcel=parcel,
        vehicle=vehicle,
        landing_settings=landing.model_dump(mode="json"),
        route_length_m=estimate.length_m,
        estimated_flight_time_s=estimate.round_trip_time_s,
        created_by_id=actor.user_id,
        points=[
            DeliveryPoint(seq=seq, lat=point.lat, lon=point.lon, alt_amsl=point.alt_amsl)
            for seq, point in enumerate(points)
        ],
    )
    session.add(delivery)
    await parcels.set_status(session, parcel, ParcelStatus.ASSIGNED, expect=parcels.DISPATCHABLE)
    await session.flush()
    audit.record(
        session,
        actor,
        "delivery.create",
        "delivery",
        delivery.id,
        parcel_id=parcel.id,
        vehicle_id=vehicle.id,
        points=len(points),
    )
    return delivery


async def cancel_delivery(session: AsyncSession, actor: Actor, delivery_id: int) -> Delivery:
    """Cancel a delivery that has not started; its parcel is free for another delivery."""
    delivery = await get_delivery(session, delivery_id)
    await transition(
        session,
        delivery,
        DeliveryStatus.CANCELLED,
        expect=(DeliveryStatus.PLANNED,),
        what=f"delivery {delivery.id}",
        why="only a planned delivery can be cancelled",
        ended_at=utc_now(),
        result=f"cancelled by {actor.name}",
    )
    await parcels.set_status(
        session, delivery.parcel, ParcelStatus.REGISTERED, expect=(ParcelStatus.ASSIGNED,)
    )
    audit.record(session, actor, "delivery.cancel", "delivery", delivery.id)
    await session.commit()
    return delivery


async def active_delivery_of(
    session: AsyncSession, vehicle_id: int, *, other_than: int | None = None
) -> Delivery | None:
    """The delivery the vehicle is flying (or about to), if any."""
    query = select(Delivery).where(
        Delivery.vehicle_id == vehicle_id, Delivery.status.in_(UNDER_WAY)
    )
    if other_than is not None:
        query = query.where(Delivery.id != other_than)
    return (await session.scalars(query)).first()


async def track_of(session: AsyncSession, delivery_id: int) -> Sequence[TrackPoint]:
    query = (
        select(TrackPoint)
        .where(TrackPoint.delivery_id == delivery_id)
        .order_by(TrackPoint.ts, TrackPoint.id)
    )
    return (await session.scalars(query)).all()
