"""COMMAND_LONG / COMMAND_INT as PX4 answers them (commander, navigator, payload deliverer).

``handle_command`` returns the COMMAND_ACKs to send now; late answers (the
gripper's ACCEPTED) arrive through ``SimVehicle.acks``. ``None`` in the
returned list's place means PX4 stays silent (it does for ARM_DISARM with a
param1 other than 0/1, and for DO_GRIPPER without a gripper). Commands the
simulated PX4 does not know get UNSUPPORTED. Message requests
(REQUEST_MESSAGE, SET_MESSAGE_INTERVAL, ...) belong to the MAVLink layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.autopilot.context import Home
from drone_agent.sim.autopilot.gripper import Ack
from drone_agent.sim.autopilot.modes import NavState, nav_state_from_set_mode
from drone_agent.sim.autopilot.navigator import Reposition

if TYPE_CHECKING:
    from drone_agent.sim.vehicle import SimVehicle

ACCEPTED = mav.MAV_RESULT_ACCEPTED
REJECTED = mav.MAV_RESULT_TEMPORARILY_REJECTED
DENIED = mav.MAV_RESULT_DENIED
UNSUPPORTED = mav.MAV_RESULT_UNSUPPORTED
NAV_PRECLAND = 23  # PX4's VEHICLE_CMD_NAV_PRECLAND (MAV_CMD_NAV_PRECLAND is not in common.xml)


@dataclass(frozen=True)
class Command:
    command: int
    params: tuple[float, float, float, float, float, float, float]
    source: tuple[int, int]  # (system, component) of the sender
    frame: int | None = None  # COMMAND_INT only; then params[4:6] are lat/lon * 1e7

    def lat_lon(self) -> tuple[float, float]:
        x, y = self.params[4], self.params[5]
        return (x * 1e-7, y * 1e-7) if self.frame is not None else (x, y)

    def alt_amsl(self, home_alt_amsl: float) -> float:
        relative = self.frame in (
            mav.MAV_FRAME_GLOBAL_RELATIVE_ALT,
            mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        )
        return self.params[6] + home_alt_amsl if relative else self.params[6]


def handle_command(vehicle: SimVehicle, cmd: Command) -> list[Ack]:
    result = _dispatch(vehicle, cmd)
    if result is None:
        return []
    if isinstance(result, list):
        return result
    return [Ack(cmd.command, result, *cmd.source)]


def _mode(vehicle: SimVehicle, state: NavState) -> int:
    return ACCEPTED if vehicle.commander.request_mode(state, vehicle.context()) else REJECTED


def _dispatch(vehicle: SimVehicle, cmd: Command) -> int | list[Ack] | None:  # noqa: C901 - one branch per command
    c, p = cmd.command, cmd.params
    ctx = vehicle.context()
    commander = vehicle.commander
    if c == mav.MAV_CMD_COMPONENT_ARM_DISARM:
        action = round(p[0]) if math.isfinite(p[0]) else -1
        forced = math.isfinite(p[1]) and round(p[1]) == 21196
        if action == 1:
            return ACCEPTED if commander.arm(ctx, forced) else REJECTED
        if action == 0:
            return ACCEPTED if commander.disarm(ctx, forced) else REJECTED
        vehicle.say(mav.MAV_SEVERITY_CRITICAL, f"Unsupported ARM_DISARM param: {p[0]:.3f}")
        return None
    if c == mav.MAV_CMD_DO_SET_MODE:
        state = nav_state_from_set_mode(
            int(p[0]) if math.isfinite(p[0]) else 0, int(p[1]), int(p[2])
        )
        if state is None:
            vehicle.say(mav.MAV_SEVERITY_CRITICAL, "Unsupported auto mode")
            return REJECTED
        return _mode(vehicle, state)
    if c == mav.MAV_CMD_NAV_TAKEOFF:
        vehicle.nav.takeoff_alt_amsl = p[6] if math.isfinite(p[6]) else None
        if vehicle.nav.takeoff_alt_amsl is None:
            vehicle.say(
                mav.MAV_SEVERITY_INFO,
                f"Using default takeoff altitude: {vehicle.params['MIS_TAKEOFF_ALT']:.1f} m",
            )
        return _mode(vehicle, NavState.AUTO_TAKEOFF)
    if c == mav.MAV_CMD_NAV_LAND:
        vehicle.say(mav.MAV_SEVERITY_INFO, "Landing at current position")
        return _mode(vehicle, NavState.AUTO_LAND)
    if c == NAV_PRECLAND:
        return _mode(vehicle, NavState.AUTO_PRECLAND)
    if c == mav.MAV_CMD_NAV_RETURN_TO_LAUNCH:
        result = _mode(vehicle, NavState.AUTO_RTL)
        if result == ACCEPTED:
            vehicle.say(mav.MAV_SEVERITY_INFO, "Returning to launch")
        return result
    if c == mav.MAV_CMD_DO_REPOSITION:
        flags = int(p[1]) if math.isfinite(p[1]) else 0
        if flags & 1 == 0 or flags & ~1:
            return UNSUPPORTED
        if math.isfinite(p[6]) and not -1000.0 < p[6] < 20000.0:
            return DENIED  # an altitude no vehicle can fly to
        result = _mode(vehicle, NavState.AUTO_LOITER)
        if result == ACCEPTED and ctx.home is not None:
            lat, lon = cmd.lat_lon()
            here = ctx.position_m
            n, e = (
                ctx.ne_of(lat, lon)
                if math.isfinite(lat) and math.isfinite(lon)
                else (here[0], here[1])
            )
            alt = cmd.alt_amsl(ctx.home.alt_amsl) if math.isfinite(p[6]) else ctx.alt_amsl
            vehicle.nav.reposition = Reposition(
                n, e, alt, p[0], math.radians(p[3]) if math.isfinite(p[3]) else math.nan
            )
        return result
    if c == mav.MAV_CMD_MISSION_START:
        if not vehicle.store.valid:
            vehicle.say(mav.MAV_SEVERITY_CRITICAL, "Mission start denied! No valid mission")
            return DENIED
        if not vehicle.store.ready(ctx.time_s):
            return REJECTED  # just uploaded: the navigator has not taken it in yet
        if not (math.isfinite(p[0]) and -1 <= p[0] < vehicle.store.count):
            return DENIED
        if p[0] >= 0:
            vehicle.store.current_seq = int(p[0])
        if commander.request_mode(NavState.AUTO_MISSION, ctx) and commander.arm(ctx):
            return ACCEPTED
        return REJECTED
    if c == mav.MAV_CMD_DO_SET_MISSION_CURRENT:
        seq = int(p[0]) if math.isfinite(p[0]) else -1
        if not 0 <= seq < vehicle.store.count:
            return DENIED
        vehicle.store.current_seq = seq
        vehicle.nav.mission.finished = False
        vehicle.nav.mission.restart_item()
        return ACCEPTED
    if c == mav.MAV_CMD_DO_CHANGE_SPEED:
        if math.isfinite(p[1]) and p[1] > 0.0:
            vehicle.nav.mission.cruise_m_s = p[1]
        return ACCEPTED
    if c == mav.MAV_CMD_DO_GRIPPER:
        action = round(p[1]) if math.isfinite(p[1]) else -1
        return vehicle.gripper.command(vehicle.time_s, action, cmd.source)
    if c == mav.MAV_CMD_DO_SET_HOME:
        if p[0] > 0.5:
            vehicle.set_home_here(force=True)
            return ACCEPTED
        lat, lon = cmd.lat_lon()
        if not all(math.isfinite(v) for v in (lat, lon, p[6])):
            return DENIED
        if vehicle.origin is None:
            return REJECTED  # PX4: no global local-position reference yet
        n, e = ctx.ne_of(lat, lon)
        yaw = math.radians(p[3]) if math.isfinite(p[3]) else 0.0
        vehicle.home = Home(n, e, p[6], yaw, manual=True)
        return ACCEPTED
    if c == mav.MAV_CMD_DO_FLIGHTTERMINATION:
        if p[0] > 0.5 and commander.armed:
            commander.disarm(ctx, forced=True, reason="flight termination")
            return ACCEPTED
        return DENIED
    return UNSUPPORTED
