"""PX4's commander: arming, mode changes, the land detector, auto-disarm and failsafes.

Behaviour (PX4 1.15 ``Commander.cpp``, ``UserModeIntention``, checked on SITL):

* Arming is refused (TEMPORARILY_REJECTED + "Arming denied: Resolve system
  health failures first") while the health checks have not passed since boot
  (``health_checks_s``), without a GPS fix / global position in a mode that
  needs one, with no valid mission in Mission mode, without a fresh offboard
  stream in Offboard, or with the battery below BAT_CRIT_THR. Disarming in the
  air is refused unless forced (param2 21196).
* A mode change while disarmed is always accepted (the heartbeat shows the new
  mode even if it could not run); while armed, a mode that cannot run is
  TEMPORARILY_REJECTED (Offboard with no setpoint stream: "Switching to
  Offboard is currently not available").
* Land detector: ON_GROUND -> in air once the vehicle leaves the surface
  ("Takeoff detected"); in air -> landed after ``LAND_DETECT_S`` of ground
  contact ("Landing detected"). Auto-disarm COM_DISARM_LAND after landing and
  COM_DISARM_PRFLT after arming without taking off.
* Offboard loss: no setpoint for COM_OF_LOSS_T while in Offboard ->
  COM_OBL_RC_ACT (0 Position, 1 Altitude, 2 Manual, 3 Return, 4 Land, 5 Hold,
  6 Terminate, 7 Disarm).
* A mission flown to its end in the air switches to AUTO.LOITER, as PX4's commander does.
* Battery: warnings at BAT_LOW_THR / BAT_CRIT_THR; COM_LOW_BAT_ACT 2 lands at
  critical, 3 returns at critical and lands at BAT_EMERGEN_THR.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.autopilot.context import FlightContext, Say
from drone_agent.sim.autopilot.mission import MissionStore
from drone_agent.sim.autopilot.modes import NavState
from drone_agent.sim.autopilot.navigator import Navigator
from drone_agent.sim.autopilot.params import ParamTable

FORCE_MAGIC = 21196
LAND_DETECT_S = 1.0  # ground contact -> maybe landed -> landed (PX4's LNDMC trigger times)
TAKEOFF_DETECT_S = 0.3
_OBL_ACTIONS = {
    0: NavState.POSCTL,
    1: NavState.ALTCTL,
    2: NavState.MANUAL,
    3: NavState.AUTO_RTL,
    4: NavState.AUTO_LAND,
    5: NavState.AUTO_LOITER,
}
_PREVENTS_ARMING = (NavState.AUTO_RTL, NavState.AUTO_LAND, NavState.AUTO_PRECLAND)


class Commander:
    def __init__(
        self,
        params: ParamTable,
        navigator: Navigator,
        store: MissionStore,
        say: Say,
        health_checks_s: float,
    ) -> None:
        self.params = params
        self.nav = navigator
        self.store = store
        self.say = say
        self.health_checks_s = health_checks_s
        self.armed = False
        self.nav_state = NavState.AUTO_LOITER
        self.mode_after_disarm = (
            NavState.AUTO_LOITER
        )  # UserModeIntention::_nav_state_after_disarming
        self.landed = True
        self.ever_took_off = False
        self.offboard_last_s = -1e9
        self.battery_remaining = 1.0
        self.position_valid = False  # the estimator has a global position (set by the vehicle)
        self._armed_at_s = 0.0
        self._landed_at_s = 0.0
        self._contact_since_s: float | None = None
        self._airborne_since_s: float | None = None
        self._battery_level = 0  # 0 ok, 1 low, 2 critical, 3 emergency

    # ----------------------------------------------------------------- checks

    def offboard_available(self, now_s: float) -> bool:
        return now_s - self.offboard_last_s <= max(self.params["COM_OF_LOSS_T"], 0.1)

    def can_run(self, state: NavState, ctx: FlightContext) -> bool:
        if state.needs_position and not self._has_position(ctx):
            return False
        if state is NavState.AUTO_MISSION:
            return self.store.ready(ctx.time_s)
        if state is NavState.OFFBOARD:
            return self.offboard_available(ctx.time_s)
        return True

    def _has_position(self, ctx: FlightContext) -> bool:
        return ctx.home is not None and self.position_valid

    def can_arm(self, ctx: FlightContext) -> bool:
        """PX4's health report for the current mode: SYS_STATUS's PREARM_CHECK bit."""
        return self._arming_refusal(ctx) is None

    def _arming_refusal(self, ctx: FlightContext) -> str | None:
        if ctx.time_s < self.health_checks_s:
            return "Preflight Fail: ekf2 not yet initialized"
        if self.nav_state.needs_position and not self._has_position(ctx):
            return "Preflight Fail: No valid global position"
        if self.nav_state in _PREVENTS_ARMING:
            return f"Arming denied: not possible in {self.nav_state.name.lower()} mode"
        if not self.can_run(self.nav_state, ctx):
            return "Preflight Fail: flight mode not available"
        if self.battery_remaining < self.params["BAT_CRIT_THR"]:
            return "Preflight Fail: battery unhealthy"
        return None

    # ----------------------------------------------------------------- actions

    def arm(self, ctx: FlightContext, forced: bool = False) -> bool:
        if self.armed:
            return True
        refusal = None if forced else self._arming_refusal(ctx)
        if refusal is not None:
            self.say(mav.MAV_SEVERITY_CRITICAL, refusal)
            self.say(
                mav.MAV_SEVERITY_CRITICAL, "Arming denied: Resolve system health failures first"
            )
            return False
        self.armed = True
        self.ever_took_off = False
        self._armed_at_s = ctx.time_s
        self.say(mav.MAV_SEVERITY_INFO, "Armed by external command")
        self.nav.enter(self.nav_state, ctx)
        return True

    def disarm(
        self, ctx: FlightContext, forced: bool = False, reason: str = "external command"
    ) -> bool:
        if not self.armed:
            return True
        if not self.landed and not forced:
            self.say(mav.MAV_SEVERITY_CRITICAL, "Disarming denied: not landed")
            return False
        self.armed = False
        self.say(mav.MAV_SEVERITY_INFO, f"Disarmed by {reason}")
        # PX4 returns to the last user-chosen mode that allows arming (not Land / Return).
        self.set_mode(self.mode_after_disarm, ctx, user=False)
        return True

    def request_mode(self, state: NavState, ctx: FlightContext) -> bool:
        """The user intends ``state``: always allowed while disarmed, else only if it can run."""
        if self.armed and not self.can_run(state, ctx):
            if state is NavState.OFFBOARD:
                self.say(
                    mav.MAV_SEVERITY_CRITICAL, "Switching to Offboard is currently not available"
                )
            else:
                self.say(
                    mav.MAV_SEVERITY_CRITICAL,
                    f"Switching to {state.name.lower()} is currently not possible",
                )
            return False
        self.set_mode(state, ctx, user=True)
        return True

    def set_mode(self, state: NavState, ctx: FlightContext, user: bool = False) -> None:
        """Switch modes; ``user`` marks the operator's intention (failsafes and internal switches are not)."""
        self.nav_state = state
        if user and state not in _PREVENTS_ARMING:
            self.mode_after_disarm = state
        self.nav.enter(state, ctx)

    # ----------------------------------------------------------------- every step

    def update(self, ctx: FlightContext, on_surface: bool) -> None:
        self._land_detector(ctx, on_surface)
        if not self.armed:
            return
        p = self.params
        if (
            self.landed
            and self.ever_took_off
            and ctx.time_s - self._landed_at_s >= p["COM_DISARM_LAND"] > 0
        ):
            self.disarm(ctx, reason="landing")
        elif not self.ever_took_off and ctx.time_s - self._armed_at_s >= p["COM_DISARM_PRFLT"] > 0:
            self.disarm(ctx, reason="auto preflight disarming")
        elif self.nav_state is NavState.AUTO_TAKEOFF and self.nav.takeoff_done:
            self.set_mode(NavState.AUTO_LOITER, ctx, user=True)
        elif (
            self.nav_state is NavState.AUTO_MISSION
            and not self.landed
            and self.nav.mission.finished
        ):
            # PX4's commander: a mission flown to its end in the air leaves AUTO.MISSION for
            # AUTO.LOITER (the operator's intention changes with it).
            self.set_mode(NavState.AUTO_LOITER, ctx, user=True)
        elif (
            self.nav_state is NavState.OFFBOARD
            and ctx.time_s - self.offboard_last_s > p["COM_OF_LOSS_T"]
        ):
            self._offboard_lost(ctx)
        self._battery_failsafe(ctx)

    def _land_detector(self, ctx: FlightContext, on_surface: bool) -> None:
        now = ctx.time_s
        if self.landed:
            if on_surface or not self.armed:
                self._airborne_since_s = None
            elif self._airborne_since_s is None:
                self._airborne_since_s = now
            elif now - self._airborne_since_s >= TAKEOFF_DETECT_S:
                self.landed, self.ever_took_off = False, True
                self.say(mav.MAV_SEVERITY_INFO, "Takeoff detected")
        else:
            if not on_surface:
                self._contact_since_s = None
            elif self._contact_since_s is None:
                self._contact_since_s = now
            elif now - self._contact_since_s >= LAND_DETECT_S:
                self.landed, self._landed_at_s = True, now
                self.say(mav.MAV_SEVERITY_INFO, "Landing detected")

    def _offboard_lost(self, ctx: FlightContext) -> None:
        action = int(self.params["COM_OBL_RC_ACT"])
        self.say(mav.MAV_SEVERITY_CRITICAL, "Failsafe activated: no offboard")
        if action in (6, 7):
            self.disarm(ctx, forced=True, reason="failsafe")
            return
        self.set_mode(_OBL_ACTIONS.get(action, NavState.POSCTL), ctx)

    def _battery_failsafe(self, ctx: FlightContext) -> None:
        p = self.params
        rem = self.battery_remaining
        level = (
            3
            if rem < p["BAT_EMERGEN_THR"]
            else 2
            if rem < p["BAT_CRIT_THR"]
            else 1
            if rem < p["BAT_LOW_THR"]
            else 0
        )
        if level <= self._battery_level:
            return
        self._battery_level = level
        names = {1: "Low battery level", 2: "Critical battery level", 3: "Emergency battery level"}
        self.say(
            mav.MAV_SEVERITY_WARNING if level == 1 else mav.MAV_SEVERITY_CRITICAL,
            f"{names[level]}!",
        )
        action = int(p["COM_LOW_BAT_ACT"])
        if self.landed:
            return
        if (action == 2 and level >= 2) or (action == 3 and level >= 3):
            self.set_mode(NavState.AUTO_LAND, ctx)
        elif action == 3 and level == 2:
            self.set_mode(NavState.AUTO_RTL, ctx)
