"""What the flight logic sees each step, and the small shapes it hands back.

Navigation works in the *estimated* world frame (NED metres about the world
origin, as the EKF believes it): PX4 flies on its estimate, so a wandering GPS
error moves the true vehicle (``FlightContext.to_true`` turns an estimated-frame
target into the physics frame by removing the estimate's error).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from drone_agent.sim.autopilot.params import ParamTable
from drone_agent.sim.physics import Setpoint
from drone_agent.sim.rotation import Vec3
from drone_agent.sim.world import World

Say = Callable[[int, str], None]  # (MAV_SEVERITY, text): a STATUSTEXT


class SetpointKind(Enum):
    """PX4's position_setpoint type, which EXTENDED_SYS_STATE's landed state reads."""

    IDLE = "idle"
    POSITION = "position"
    TAKEOFF = "takeoff"
    LAND = "land"
    OFFBOARD = "offboard"


@dataclass(frozen=True)
class Home:
    north_m: float  # estimated world frame
    east_m: float
    alt_amsl: float
    yaw_rad: float
    #: Set by MAV_CMD_DO_SET_HOME with coordinates: PX4 then no longer moves home by itself.
    manual: bool = False


@dataclass(frozen=True)
class FlightContext:
    time_s: float
    armed: bool
    landed: bool
    position_m: Vec3  # estimated, world NED
    velocity_m_s: Vec3
    yaw_rad: float
    estimate_error_m: Vec3  # estimate minus truth (the GPS drift the EKF follows)
    height_above_ground_m: float  # range finder when valid, else above home
    rangefinder_valid: bool
    home: Home | None
    params: ParamTable
    world: World

    @property
    def alt_amsl(self) -> float:
        return self.world.ground_alt_amsl - self.position_m[2]

    def down_of(self, alt_amsl: float) -> float:
        return self.world.ground_alt_amsl - alt_amsl

    def ne_of(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        return self.world.projection.project(lat_deg, lon_deg)

    def horizontal_distance_m(self, north_m: float, east_m: float) -> float:
        return math.hypot(north_m - self.position_m[0], east_m - self.position_m[1])

    def to_true(self, setpoint: Setpoint) -> Setpoint:
        p = setpoint.position_ned_m
        err = self.estimate_error_m
        return Setpoint(
            position_ned_m=(p[0] - err[0], p[1] - err[1], p[2] - err[2]),
            velocity_ned_m_s=setpoint.velocity_ned_m_s,
            yaw_rad=setpoint.yaw_rad,
            yaw_rate_rad_s=setpoint.yaw_rate_rad_s,
            smooth=setpoint.smooth,
            max_speed_xy_m_s=setpoint.max_speed_xy_m_s,
            max_speed_up_m_s=setpoint.max_speed_up_m_s,
            max_speed_down_m_s=setpoint.max_speed_down_m_s,
        )


def idle_on_ground() -> Setpoint:
    """Armed on the ground with nothing to do: idle thrust, pressed onto the gear."""
    return Setpoint.velocity(0.0, 0.0, 0.5)


def land_descent_speed_m_s(ctx: FlightContext) -> float:
    """PX4's landing speed profile (MPC_LAND_ALT1/2/3, MPC_Z_V_AUTO_DN, MPC_LAND_SPEED, MPC_LAND_CRWL)."""
    p = ctx.params
    h = ctx.height_above_ground_m
    fast, slow = p["MPC_Z_V_AUTO_DN"], p["MPC_LAND_SPEED"]
    alt1, alt2 = p["MPC_LAND_ALT1"], p["MPC_LAND_ALT2"]
    if ctx.rangefinder_valid and h < p["MPC_LAND_ALT3"]:
        return p["MPC_LAND_CRWL"]
    if h > alt1:
        return fast
    if h > alt2 and alt1 > alt2:
        return slow + (fast - slow) * (h - alt2) / (alt1 - alt2)
    return slow


def bearing_yaw(ctx: FlightContext, north_m: float, east_m: float, keep: float) -> float:
    """Face the direction of travel while far from the target (PX4 MPC_YAW_MODE 0)."""
    dn, de = north_m - ctx.position_m[0], east_m - ctx.position_m[1]
    return math.atan2(de, dn) if math.hypot(dn, de) > 5.0 else keep
