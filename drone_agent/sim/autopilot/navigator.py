"""PX4's navigator and flight tasks for the modes Skydrop uses, producing setpoints.

* AUTO_TAKEOFF: climb at MPC_TKO_SPEED to the commanded altitude (NAV_TAKEOFF
  param7, else home + MIS_TAKEOFF_ALT); then ``takeoff_done`` (the commander
  switches to Hold, COM_TAKEOFF_ACT 0).
* AUTO_LOITER (Hold) and the manual position modes (no RC: sticks centred):
  hold where the mode began, or fly to a DO_REPOSITION target.
* AUTO_MISSION: ``MissionRunner``.
* AUTO_RTL (RTL_TYPE 0, home): climb to the return altitude (RTL_RETURN_ALT,
  or less inside RTL_MIN_DIST by the RTL_CONE_ANG cone; never down), fly home
  at cruise speed, descend to RTL_DESCEND_ALT, wait RTL_LAND_DELAY (< 0:
  forever), land.
* AUTO_LAND / AUTO_PRECLAND: descend where the mode began with PX4's landing
  speed profile (precision landing without a beacon falls back to this).
* OFFBOARD: the last SET_POSITION_TARGET_* setpoint, unsmoothed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.autopilot.context import (
    FlightContext,
    Say,
    SetpointKind,
    bearing_yaw,
    idle_on_ground,
    land_descent_speed_m_s,
)
from drone_agent.sim.autopilot.gripper import Gripper
from drone_agent.sim.autopilot.mission import MissionStore
from drone_agent.sim.autopilot.mission_runner import MissionRunner
from drone_agent.sim.autopilot.modes import NavState
from drone_agent.sim.physics import Setpoint
from drone_agent.sim.rotation import Vec3

NAN = float("nan")


@dataclass(frozen=True)
class OffboardTarget:
    """An offboard setpoint in the estimated world frame; NaN components are not controlled."""

    position_m: Vec3
    velocity_m_s: Vec3
    yaw_rad: float
    yaw_rate_rad_s: float


@dataclass(frozen=True)
class Reposition:
    north_m: float
    east_m: float
    alt_amsl: float
    speed_m_s: float  # NaN: cruise
    yaw_rad: float


class Navigator:
    def __init__(self, store: MissionStore, gripper: Gripper, say: Say) -> None:
        self.say = say
        self.mission = MissionRunner(store, gripper, say)
        self.state = NavState.AUTO_LOITER
        self.kind = SetpointKind.IDLE
        self.takeoff_alt_amsl: float | None = None
        self.takeoff_done = False
        self.reposition: Reposition | None = None
        self.offboard: OffboardTarget | None = None
        self._anchor: Vec3 | None = None
        self._takeoff_target: Vec3 | None = None
        self._yaw = 0.0
        self._rtl_phase = ""
        self._rtl_alt = 0.0
        self._rtl_loiter_d = 0.0
        self._phase_started_s = 0.0

    def enter(self, state: NavState, ctx: FlightContext) -> None:
        """The commander switched to ``state``: start it from the current situation."""
        after_takeoff = self.state is NavState.AUTO_TAKEOFF and self.takeoff_done
        self.state = state
        self._anchor = None if ctx.landed else ctx.position_m
        if after_takeoff and self._takeoff_target is not None:
            self._anchor = self._takeoff_target  # hold at the takeoff altitude, not where detected
        elif state is NavState.AUTO_LOITER and not ctx.landed:
            self._anchor = _stop_point(ctx)
        self._yaw = ctx.yaw_rad
        self.takeoff_done = False
        self.reposition = None  # a new mode request (even Hold again) ends a DO_REPOSITION
        if state is NavState.AUTO_MISSION:
            if (
                self.mission.finished and ctx.landed
            ):  # a flown mission starts over from its first item
                self.mission.store.current_seq = 0
                self.mission.finished = False
            self.mission.restart_item()
        if state is NavState.AUTO_RTL:
            self._rtl_phase = ""

    def step(self, ctx: FlightContext) -> Setpoint:
        if not ctx.armed:
            self.kind = SetpointKind.IDLE
            return idle_on_ground()
        s = self.state
        if s is NavState.AUTO_MISSION:
            sp, self.kind = self.mission.step(ctx)
        elif s is NavState.AUTO_TAKEOFF:
            sp, self.kind = self._takeoff(ctx)
        elif s is NavState.AUTO_RTL:
            sp, self.kind = self._rtl(ctx)
        elif s in (NavState.AUTO_LAND, NavState.AUTO_PRECLAND):
            sp, self.kind = self._land(ctx)
        elif s is NavState.OFFBOARD:
            sp, self.kind = self._offboard(ctx)
        else:
            sp, self.kind = self._hold(ctx)
        return ctx.to_true(sp)

    # ----------------------------------------------------------------- modes

    def _anchor_or_here(self, ctx: FlightContext) -> Vec3:
        if self._anchor is None:
            self._anchor = ctx.position_m
        return self._anchor

    def _hold(self, ctx: FlightContext) -> tuple[Setpoint, SetpointKind]:
        if ctx.landed:
            if self.reposition is None:
                return idle_on_ground(), SetpointKind.IDLE
        r = self.reposition
        if r is not None:
            d = ctx.down_of(r.alt_amsl)
            if ctx.landed:  # a reposition from the ground takes off first, as PX4
                sp = Setpoint.position(ctx.position_m[0], ctx.position_m[1], d, self._yaw)
                return sp.with_limits(up=ctx.params["MPC_TKO_SPEED"]), SetpointKind.TAKEOFF
            yaw = (
                r.yaw_rad
                if math.isfinite(r.yaw_rad)
                else bearing_yaw(ctx, r.north_m, r.east_m, self._yaw)
            )
            self._yaw = yaw
            speed = (
                r.speed_m_s if math.isfinite(r.speed_m_s) and r.speed_m_s > 0 else self._cruise(ctx)
            )
            sp = Setpoint.position(r.north_m, r.east_m, d, yaw)
            return sp.with_limits(
                xy=speed, up=ctx.params["MPC_Z_V_AUTO_UP"], down=ctx.params["MPC_Z_V_AUTO_DN"]
            ), SetpointKind.POSITION
        n, e, d = self._anchor_or_here(ctx)
        return Setpoint.position(n, e, d, self._yaw), SetpointKind.POSITION

    def _takeoff(self, ctx: FlightContext) -> tuple[Setpoint, SetpointKind]:
        assert ctx.home is not None
        target = self.takeoff_alt_amsl
        if target is None:
            target = ctx.home.alt_amsl + ctx.params["MIS_TAKEOFF_ALT"]
        if self._anchor is None or ctx.landed:
            self._anchor = ctx.position_m
        n, e, _ = self._anchor
        self._takeoff_target = (n, e, ctx.down_of(target))
        if not ctx.landed and ctx.alt_amsl >= target - ctx.params["NAV_MC_ALT_RAD"]:
            self.takeoff_done = True
        sp = Setpoint.position(n, e, ctx.down_of(target), self._yaw)
        return sp.with_limits(up=ctx.params["MPC_TKO_SPEED"]), SetpointKind.TAKEOFF

    def _land(self, ctx: FlightContext) -> tuple[Setpoint, SetpointKind]:
        if ctx.landed:
            return idle_on_ground(), SetpointKind.IDLE
        n, e, _ = self._anchor_or_here(ctx)
        sp = Setpoint(
            position_ned_m=(n, e, NAN),
            velocity_ned_m_s=(0.0, 0.0, land_descent_speed_m_s(ctx)),
            yaw_rad=self._yaw,
        )
        return sp, SetpointKind.LAND

    def _offboard(self, ctx: FlightContext) -> tuple[Setpoint, SetpointKind]:
        o = self.offboard
        if o is None:
            return self._hold(ctx)
        sp = Setpoint(
            position_ned_m=o.position_m,
            velocity_ned_m_s=o.velocity_m_s,
            yaw_rad=o.yaw_rad,
            yaw_rate_rad_s=o.yaw_rate_rad_s,
        )
        return sp, SetpointKind.OFFBOARD

    def _cruise(self, ctx: FlightContext) -> float:
        c = self.mission.cruise_m_s
        return c if c is not None else ctx.params["MPC_XY_CRUISE"]

    def _rtl_return_alt(self, ctx: FlightContext) -> float:
        """RTL::calculate_return_alt_from_cone_half_angle."""
        assert ctx.home is not None
        p = ctx.params
        home = ctx.home
        dist = ctx.horizontal_distance_m(home.north_m, home.east_m)
        alt = home.alt_amsl + p["RTL_RETURN_ALT"]
        if dist <= p["NAV_ACC_RAD"]:
            alt = home.alt_amsl + 2.0 * dist
        else:
            if dist <= p["RTL_MIN_DIST"] and p["RTL_CONE_ANG"] > 0:
                cone = math.radians(min(max(p["RTL_CONE_ANG"], 1.0), 89.0))
                alt = min(dist / math.tan(cone) + home.alt_amsl, alt)
            alt = max(alt, home.alt_amsl + 2.0 * p["NAV_ACC_RAD"])
        return max(alt, ctx.alt_amsl)

    def _rtl(self, ctx: FlightContext) -> tuple[Setpoint, SetpointKind]:
        home = ctx.home
        assert home is not None
        p = ctx.params
        if self._rtl_phase == "":
            self._rtl_alt = self._rtl_return_alt(ctx)
            self._rtl_phase = "climb"
            self._anchor = ctx.position_m
            self.say(
                mav.MAV_SEVERITY_INFO,
                f"RTL: start return at {self._rtl_alt:.0f} m ({self._rtl_alt - home.alt_amsl:.0f} m above destination)",
            )
        if ctx.landed and self._rtl_phase != "land":
            return idle_on_ground(), SetpointKind.IDLE
        n0, e0, _ = self._anchor_or_here(ctx)
        if self._rtl_phase == "climb":
            if ctx.alt_amsl >= self._rtl_alt - p["NAV_MC_ALT_RAD"]:
                self._rtl_phase = "return"
            sp = Setpoint.position(n0, e0, ctx.down_of(self._rtl_alt), self._yaw)
            return sp.with_limits(up=p["MPC_Z_V_AUTO_UP"]), SetpointKind.POSITION
        if self._rtl_phase == "return":
            if ctx.horizontal_distance_m(home.north_m, home.east_m) <= p["NAV_ACC_RAD"]:
                self._rtl_phase = "descend"
            self._yaw = bearing_yaw(ctx, home.north_m, home.east_m, self._yaw)
            sp = Setpoint.position(home.north_m, home.east_m, ctx.down_of(self._rtl_alt), self._yaw)
            return sp.with_limits(xy=self._cruise(ctx)), SetpointKind.POSITION
        loiter_alt = home.alt_amsl + p["RTL_DESCEND_ALT"]
        if self._rtl_phase == "descend":
            if ctx.alt_amsl <= loiter_alt + p["NAV_MC_ALT_RAD"]:
                self._rtl_phase, self._phase_started_s = "loiter", ctx.time_s
                self._rtl_loiter_d = ctx.down_of(min(loiter_alt, ctx.alt_amsl))
            sp = Setpoint.position(
                home.north_m, home.east_m, ctx.down_of(min(loiter_alt, self._rtl_alt)), home.yaw_rad
            )
            return sp.with_limits(down=p["MPC_Z_V_AUTO_DN"]), SetpointKind.POSITION
        if self._rtl_phase == "loiter":
            delay = p["RTL_LAND_DELAY"]
            if delay >= 0.0 and ctx.time_s - self._phase_started_s >= delay:
                self._rtl_phase = "land"
                self.say(mav.MAV_SEVERITY_INFO, "RTL: land at destination")
            sp = Setpoint.position(home.north_m, home.east_m, self._rtl_loiter_d, home.yaw_rad)
            return sp, SetpointKind.POSITION
        if ctx.landed:
            return idle_on_ground(), SetpointKind.IDLE
        sp = Setpoint(
            position_ned_m=(home.north_m, home.east_m, NAN),
            velocity_ned_m_s=(0.0, 0.0, land_descent_speed_m_s(ctx)),
            yaw_rad=home.yaw_rad,
        )
        return sp, SetpointKind.LAND


def _stop_point(ctx: FlightContext) -> Vec3:
    """Where braking at MPC_ACC_HOR ends (PX4's Navigator::preproject_stop_point): Hold stops there."""
    n, e, d = ctx.position_m
    vn, ve, _ = ctx.velocity_m_s
    speed = math.hypot(vn, ve)
    if speed < 0.1:
        return (n, e, d)
    distance = speed * speed / (2.0 * ctx.params["MPC_ACC_HOR"])
    return (n + vn / speed * distance, e + ve / speed * distance, d)
