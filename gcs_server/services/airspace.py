"""Routes against the airspace: the check at planning and at start, and routes planned around zones."""

from __future__ import annotations

from collections.abc import Collection, Sequence
from datetime import datetime, timedelta

from sqlalchemy.ext.asyncio import AsyncSession

from skydrop_contracts.geo import GeoPoint
from skydrop_contracts.link import FenceZone

from ..airspace.check import Airspace, Buffers, Violation, schedule
from ..airspace.fence import fence_zones
from ..airspace.planner import PlanError, plan_route
from ..config import Settings
from ..errors import Invalid
from ..flightplan.validation import FlightEnvelope, leg_times_s
from ..models import Delivery, utc_now
from . import zones


def buffers_of(settings: Settings) -> Buffers:
    return Buffers(
        horizontal_m=settings.zone_horizontal_buffer_m, vertical_m=settings.zone_vertical_buffer_m
    )


def default_envelope(settings: Settings) -> FlightEnvelope:
    """The envelope of a newly registered vehicle, for routes checked without one."""
    return FlightEnvelope(
        flight_time_s=settings.vehicle_flight_time_s,
        cruise_speed_m_s=settings.vehicle_cruise_speed_m_s,
        climb_speed_m_s=settings.vehicle_climb_speed_m_s,
        descent_speed_m_s=settings.vehicle_descent_speed_m_s,
        battery_reserve_pct=settings.vehicle_battery_reserve_pct,
        landing_allowance_s=settings.landing_allowance_s,
    )


def _refusal(violations: Sequence[Violation]) -> Invalid:
    first = violations[0]
    more = f" (and {len(violations) - 1} more)" if len(violations) > 1 else ""
    return Invalid(
        first.message + more,
        zone_id=first.zone_id,
        leg=first.leg,
        direction=first.direction,
        violations=[v.as_body() for v in violations],
    )


async def route_violations(
    session: AsyncSession,
    settings: Settings,
    points: Sequence[GeoPoint],
    envelope: FlightEnvelope,
    departure: datetime,
) -> list[Violation]:
    """Where the flight out and back, leaving at ``departure``, meets a zone active then."""
    times = leg_times_s(points, envelope)
    windows = schedule(departure, times, envelope.landing_allowance_s)
    landed = windows[0].inbound[1] + timedelta(seconds=envelope.landing_allowance_s)
    active = await zones.active_between(session, departure, landed)
    if not active:
        return []
    return Airspace(active, points[0], buffers_of(settings)).violations(points, windows)


async def check_route(
    session: AsyncSession,
    settings: Settings,
    points: Sequence[GeoPoint],
    envelope: FlightEnvelope,
    departure: datetime | None = None,
) -> None:
    """A 422 naming the zone and the leg if the flight out and back meets an active zone."""
    violations = await route_violations(session, settings, points, envelope, departure or utc_now())
    if violations:
        raise _refusal(violations)


async def plan(
    session: AsyncSession,
    settings: Settings,
    start: GeoPoint,
    destination: GeoPoint,
    cruise_alt_amsl_m: float,
    envelope: FlightEnvelope,
    departure: datetime | None = None,
) -> list[GeoPoint]:
    """The shortest route at the cruise height clear of every zone active while it can be flown.

    The caller checks it with ``check_route`` like any other (the pads may lie in a zone).
    """
    departure = departure or utc_now()
    latest = departure + timedelta(seconds=envelope.flight_time_s)
    active = await zones.active_between(session, departure, latest)
    try:
        return plan_route(active, start, destination, cruise_alt_amsl_m, buffers_of(settings))
    except PlanError as exc:
        raise Invalid(exc.message) from None


async def delivery_fence(
    session: AsyncSession,
    settings: Settings,
    delivery: Delivery,
    enforced: Collection[int] = (),
) -> list[FenceZone]:
    """The geofence the delivery's vehicle carries: the zones active from now for as long as
    it can stay up (``airspace.fence`` says which of them a PX4 fence can hold, and why the
    ``enforced`` zones, which the route now flies into, go on board all the same)."""
    now = utc_now()
    active = await zones.active_between(
        session, now, now + timedelta(seconds=settings.vehicle_flight_time_s)
    )
    return fence_zones(active, delivery.route(), enforced=enforced) if active else []
