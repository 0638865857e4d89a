"""Stopping short of an obstacle that no map shows (the paper's §6; ``ObstacleSettings``).

PX4's collision prevention acts only in Position mode (docs: "Collision Prevention"); in
Mission mode, which the agent flies en route, PX4 flies into whatever its map lacks. So the
en-route phases ask ``obstacle_ahead`` every control step: the nearest thing the forward
sensor (OBSTACLE_DISTANCE) sees within ``stop_distance_m`` and less than ``clearance_m``
beside the course. Then the vehicle holds (PX4 Hold brakes to a stop) and the agent reports
``obstacle_detected``; the policy says what follows.
"""

from __future__ import annotations

import math

from skydrop_contracts.enums import EventKind

from ..config import ObstacleSettings
from ..vehicle.base import VehicleState
from ..vehicle.obstacle_sensor import Sighting
from .context import HoldReason, MissionContext
from .machine import Trigger

#: Below this ground speed the course is the heading (a hovering vehicle has no course).
MOVING_M_S = 0.5


def obstacle_ahead(st: VehicleState, settings: ObstacleSettings, now_s: float) -> Sighting | None:
    scan = st.obstacles
    if scan is None or st.heading_rad is None or now_s - scan.received_s > settings.stale_s:
        return None
    course = st.heading_rad
    if st.vel_ned_m_s is not None and (st.ground_speed_m_s() or 0.0) > MOVING_M_S:
        course = math.atan2(st.vel_ned_m_s[1], st.vel_ned_m_s[0])
    seen = scan.nearest_in_corridor(st.heading_rad, course, settings.clearance_m)
    return seen if seen is not None and seen.distance_m <= settings.stop_distance_m else None


async def stop_for_obstacle(ctx: MissionContext) -> Trigger | None:
    """Hold (or return home) for an obstacle in the way; None when the way is clear."""
    settings = ctx.settings.obstacles
    if not settings.enabled:
        return None
    st = ctx.vehicle.state()
    seen = obstacle_ahead(st, settings, ctx.clock())
    if seen is None:
        return None
    bearing_deg = math.degrees(seen.bearing_rad) % 360.0
    then = "waiting for the operator" if settings.policy == "hold" else "returning home"
    where = st.position
    await ctx.emit(
        EventKind.OBSTACLE_DETECTED,
        f"obstacle {seen.distance_m:.0f} m ahead, bearing {bearing_deg:.0f}°: holding, {then}",
        distance_m=round(seen.distance_m, 2),
        bearing_deg=round(bearing_deg, 1),
        policy=settings.policy,
        lat_deg=where.lat if where else None,
        lon_deg=where.lon if where else None,
        alt_amsl_m=where.alt_amsl if where else None,
        ground_speed_m_s=round(st.ground_speed_m_s() or 0.0, 2),
    )
    ctx.notes.hold_reason = HoldReason.OBSTACLE
    return Trigger.HOLD if settings.policy == "hold" else Trigger.RETURN_HOME
