"""Flies the stored mission as PX4's navigator does for a multicopter.

* TAKEOFF: climb vertically at MPC_TKO_SPEED to the item's altitude.
* WAYPOINT: fly at MPC_XY_CRUISE (or the last DO_CHANGE_SPEED) facing the
  direction of travel; reached inside the acceptance radius (param2, else
  NAV_ACC_RAD) and NAV_MC_ALT_RAD, then hold param1 seconds. A waypoint from
  the ground takes off first (MIS_TAKEOFF_ALT at least).
* LAND: fly to the point at the current altitude, then descend with PX4's
  landing speed profile until the land detector sees the ground.
* DO_CHANGE_SPEED changes the cruise speed; DO_GRIPPER runs the gripper and
  waits for it; other stored DO items pass.

Every item is "reached" in order (``MissionStore.reached_seq``: the MAVLink
layer sends MISSION_ITEM_REACHED for it, repeated as PX4 does) and the current
index moves on (MISSION_CURRENT).
"""

from __future__ import annotations

import math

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
from drone_agent.sim.autopilot.mission import MissionItem, MissionStore
from drone_agent.sim.physics import Setpoint

NAN = float("nan")


class MissionRunner:
    def __init__(self, store: MissionStore, gripper: Gripper, say: Say) -> None:
        self.store = store
        self.gripper = gripper
        self.say = say
        self.cruise_m_s: float | None = (
            None  # DO_CHANGE_SPEED, in force until the mission is replaced
        )
        self.finished = False
        self._phase = ""
        self._phase_started_s = 0.0
        self._hold_point: tuple[float, float, float] | None = None
        self._anchor_ne = (0.0, 0.0)
        self._approach_d = 0.0
        self._yaw = 0.0

    def restart_item(self) -> None:
        """(Re)enter the current item, e.g. on switching to mission mode or after a pause."""
        self._phase = ""
        self._hold_point = None

    def _set_phase(self, name: str, ctx: FlightContext) -> None:
        self._phase, self._phase_started_s = name, ctx.time_s

    def _advance(self, ctx: FlightContext) -> None:
        s = self.store
        s.reached_seq = s.current_seq
        if s.current_seq + 1 < s.count:
            s.current_seq += 1
            self.restart_item()
        else:
            self.finished = True
            self.say(
                mav.MAV_SEVERITY_INFO,
                "Mission finished, landed" if ctx.landed else "Mission finished, loitering",
            )

    def step(self, ctx: FlightContext) -> tuple[Setpoint, SetpointKind]:
        self._yaw = ctx.yaw_rad if not self._phase else self._yaw
        if self.finished or not self.store.valid:
            return self._hold(ctx)
        item = self.store.items[self.store.current_seq]
        if not item.is_nav:
            self._do_item(item, ctx)
            return self._hold(ctx)
        if item.command in (mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_CMD_NAV_VTOL_TAKEOFF):
            return self._takeoff(item, ctx)
        if item.command in (mav.MAV_CMD_NAV_LAND, mav.MAV_CMD_NAV_VTOL_LAND):
            return self._land(item, ctx)
        return self._waypoint(item, ctx)

    # ----------------------------------------------------------------- items

    def _do_item(self, item: MissionItem, ctx: FlightContext) -> None:
        if item.command == mav.MAV_CMD_DO_CHANGE_SPEED:
            if item.params[1] > 0.0:
                self.cruise_m_s = item.params[1]
            self._advance(ctx)
        elif item.command == mav.MAV_CMD_DO_GRIPPER:
            if self._phase != "gripper":
                self._set_phase("gripper", ctx)
                self.gripper.command(ctx.time_s, int(round(item.params[1])), (0, 0))
            elif not self.gripper.busy:
                self._advance(ctx)
        else:
            self._advance(ctx)

    def _hold(self, ctx: FlightContext) -> tuple[Setpoint, SetpointKind]:
        if ctx.landed:
            return idle_on_ground(), SetpointKind.IDLE
        if self._hold_point is None:
            self._hold_point = ctx.position_m
        n, e, d = self._hold_point
        return Setpoint.position(n, e, d, self._yaw), SetpointKind.POSITION

    def _takeoff(self, item: MissionItem, ctx: FlightContext) -> tuple[Setpoint, SetpointKind]:
        assert ctx.home is not None
        if self._phase != "takeoff":
            self._set_phase("takeoff", ctx)
            self._anchor_ne = (ctx.position_m[0], ctx.position_m[1])
        target_alt = max(item.alt_amsl(ctx.home.alt_amsl), ctx.home.alt_amsl + 1.0)
        n, e = self._anchor_ne
        if abs(ctx.alt_amsl - target_alt) < ctx.params["NAV_MC_ALT_RAD"] and not ctx.landed:
            self._advance(ctx)
        sp = Setpoint.position(n, e, ctx.down_of(target_alt), self._yaw)
        return sp.with_limits(up=ctx.params["MPC_TKO_SPEED"]), SetpointKind.TAKEOFF

    def _waypoint(self, item: MissionItem, ctx: FlightContext) -> tuple[Setpoint, SetpointKind]:
        assert ctx.home is not None
        p = ctx.params
        n, e = ctx.ne_of(item.lat, item.lon)
        alt = item.alt_amsl(ctx.home.alt_amsl)
        if ctx.landed or self._phase == "climb":
            # From the ground PX4 first takes off to at least MIS_TAKEOFF_ALT.
            climb_alt = max(alt, ctx.home.alt_amsl + p["MIS_TAKEOFF_ALT"])
            if self._phase != "climb":
                self._set_phase("climb", ctx)
                self._anchor_ne = (ctx.position_m[0], ctx.position_m[1])
            if abs(ctx.alt_amsl - climb_alt) < p["NAV_MC_ALT_RAD"] and not ctx.landed:
                self._set_phase("fly", ctx)
            hn, he = self._anchor_ne
            sp = Setpoint.position(hn, he, ctx.down_of(climb_alt), self._yaw)
            return sp.with_limits(up=p["MPC_TKO_SPEED"]), SetpointKind.TAKEOFF
        if self._phase not in ("fly", "hold"):
            self._set_phase("fly", ctx)
        acceptance = item.params[1] if item.params[1] > 0.0 else p["NAV_ACC_RAD"]
        close = (
            ctx.horizontal_distance_m(n, e) <= acceptance
            and abs(ctx.alt_amsl - alt) <= p["NAV_MC_ALT_RAD"]
        )
        if self._phase == "fly" and close:
            self._set_phase("hold", ctx)
        if self._phase == "hold" and ctx.time_s - self._phase_started_s >= max(item.params[0], 0.0):
            self._advance(ctx)
        yaw = (
            math.radians(item.params[3])
            if math.isfinite(item.params[3])
            else bearing_yaw(ctx, n, e, self._yaw)
        )
        self._yaw = yaw
        return self._fly_to(n, e, ctx.down_of(alt), yaw, ctx), SetpointKind.POSITION

    def _land(self, item: MissionItem, ctx: FlightContext) -> tuple[Setpoint, SetpointKind]:
        p = ctx.params
        has_point = not (item.lat == 0.0 and item.lon == 0.0) and math.isfinite(item.lat)
        n, e = (
            ctx.ne_of(item.lat, item.lon) if has_point else (ctx.position_m[0], ctx.position_m[1])
        )
        if self._phase == "":
            self._set_phase("approach", ctx)
            self._approach_d = ctx.position_m[2]
        if self._phase == "approach":
            if ctx.horizontal_distance_m(n, e) <= p["NAV_ACC_RAD"]:
                self._set_phase("descend", ctx)
            else:
                yaw = bearing_yaw(ctx, n, e, self._yaw)
                self._yaw = yaw
                return self._fly_to(n, e, self._approach_d, yaw, ctx), SetpointKind.POSITION
        if ctx.landed:
            self._advance(ctx)
            return idle_on_ground(), SetpointKind.IDLE
        sp = Setpoint(
            position_ned_m=(n, e, NAN),
            velocity_ned_m_s=(0.0, 0.0, land_descent_speed_m_s(ctx)),
            yaw_rad=self._yaw,
        )
        return sp, SetpointKind.LAND

    def _fly_to(self, n: float, e: float, d: float, yaw: float, ctx: FlightContext) -> Setpoint:
        p = ctx.params
        cruise = self.cruise_m_s if self.cruise_m_s is not None else p["MPC_XY_CRUISE"]
        sp = Setpoint.position(n, e, d, yaw)
        return sp.with_limits(xy=cruise, up=p["MPC_Z_V_AUTO_UP"], down=p["MPC_Z_V_AUTO_DN"])
