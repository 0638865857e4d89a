"""The precision lander's stages, one class each, the way the mission's phases are.

Every control step the lander (:mod:`drone_agent.vision.landing`) does what all
stages share (the landing frame, the filter, the height, the fix and the candidates:
a marker seen moves any stage to ``descending``) and then asks its stage for the
setpoint. What the stages keep between steps is one typed :class:`LanderState`.

================  ====================================================  ============================
stage             the vehicle                                            leaves for
================  ====================================================  ============================
acquiring         holds over the point (dp_n) until the marker is seen  searching, position_landing
searching         flies an expanding square about the point            position_landing
descending        tracks the estimate L down the descent profile        touchdown, holding
holding           marker lost: holds its height over L                  reacquiring
reacquiring       marker lost longer: climbs over L to see it again     position_landing
touchdown         on the pad: presses down until the autopilot sees it
position_landing  vision gave up: the agent lands by position
================  ====================================================  ============================

Any stage but the last two goes to ``descending`` when the marker is seen, and to
``position_landing`` when the landing runs out of time (``landing_timeout_s``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from drone_agent.vision.config import NotFoundPolicy
from drone_agent.vision.guidance import descent_speed, horizontal_velocity
from skydrop_contracts.enums import EventKind

if TYPE_CHECKING:
    from drone_agent.vision.landing import LandingEvent, PrecisionLander, VehicleSample


class LanderStage(StrEnum):
    """The lander's stage; its value is the ``phase`` of the agent's ``landing_estimate`` events."""

    ACQUIRING = "acquiring"  # over the point, marker not seen yet
    SEARCHING = "searching"  # flying the search pattern
    DESCENDING = "descending"  # tracking the marker down
    HOLDING = "holding"  # marker lost: height held on the last estimate
    REACQUIRING = "reacquiring"  # marker lost: climbing to see it again
    TOUCHDOWN = "touchdown"  # on the pad
    POSITION_LANDING = "position_landing"  # vision gave up: the agent lands by position


@dataclass
class LanderState:
    """What the stages share between steps: times in the vehicle's clock (s), downs NED (m)."""

    stage: LanderStage = LanderStage.ACQUIRING
    t0_s: float | None = None  # the first step
    yaw_rad: float | None = None  # the heading the landing started with, held throughout
    last_t_s: float | None = None
    period_s: float | None = None  # the control period in the vehicle's time
    last_seen_t_s: float | None = None  # the last accepted fix
    candidate_seen_t_s: float = -math.inf  # the last candidate near the estimate
    on_candidates: bool = False  # candidates alone keep the marker tracked (event sent)
    start_down_m: float | None = None  # where the landing began: the climbs' ceiling
    # The lowest point the marker was lost at: a sighting during a climb does not move it up,
    # or a pad seen in one frame of ten would ratchet the vehicle ever higher.
    lost_at_down_m: float | None = None
    search_t0_s: float = 0.0
    last_estimate_event_t_s: float = -math.inf
    gate_held_s: float = 0.0  # time the gates held the height within final_gate_height_m
    gate_open: bool = True


@dataclass
class Tick:
    """One control step as a stage sees it: the sensing done, the events so far."""

    s: VehicleSample  # the vehicle now, in the landing frame
    dt_s: float  # since the last step (0 on a repeated sample)
    height_m: float  # lens height above the pad
    estimate_ned_m: np.ndarray | None  # L after this step's fix
    accepted: bool  # this step's fix went into the estimate
    fix_ned_m: np.ndarray | None
    events: list[LandingEvent]


@dataclass(frozen=True)
class Command:
    """A stage's answer: the setpoint, and whether the step reports this step's fix."""

    velocity_ned_m_s: np.ndarray
    with_fix: bool = False
    touchdown: bool = False
    give_up: bool = False


class Stage:
    name: ClassVar[LanderStage]
    #: The landing's end: the stage keeps its setpoint without looking at the camera.
    final: ClassVar[bool] = False

    def command(self, lander: PrecisionLander, tick: Tick) -> Command:
        raise NotImplementedError


class Acquiring(Stage):
    name = LanderStage.ACQUIRING

    def command(self, lander: PrecisionLander, tick: Tick) -> Command:
        c, st, s = lander.config, lander.state, tick.s
        assert st.t0_s is not None
        waited = s.t_s - st.t0_s
        if waited > c.acquire_timeout_s:
            if c.not_found_policy is not NotFoundPolicy.SEARCH:
                return lander.give_up(
                    tick,
                    f"marker not found in {waited:.0f} s: position landing on the point",
                    "marker_not_found",
                )
            st.stage, st.search_t0_s = LanderStage.SEARCHING, s.t_s
            tick.events.append(
                (
                    EventKind.LANDING_DECISION,
                    f"marker not found in {waited:.0f} s: searching around the point",
                    {"decision": "search", "reason": "marker_not_found"},
                )
            )
            return STAGES[LanderStage.SEARCHING].command(lander, tick)
        goal = lander.guess[:2]
        v_ne = horizontal_velocity(
            c, goal - s.position_ned_m[:2], s.velocity_ned_m_s[:2], s.yaw_rad, None, st.period_s
        )
        return Command(np.array([v_ne[0], v_ne[1], 0.0]))


class Searching(Stage):
    name = LanderStage.SEARCHING

    def command(self, lander: PrecisionLander, tick: Tick) -> Command:
        c, st, s = lander.config, lander.state, tick.s
        if s.t_s - st.search_t0_s > c.search_timeout_s:
            return lander.give_up(
                tick,
                "marker not found by the search: position landing on the point",
                "search_failed",
            )
        goal = self.point(lander, s.t_s)
        v_ne = horizontal_velocity(
            c,
            goal - s.position_ned_m[:2],
            s.velocity_ned_m_s[:2],
            s.yaw_rad,
            c.search_speed_m_s,
            st.period_s,
        )
        return Command(np.array([v_ne[0], v_ne[1], 0.0]))

    @staticmethod
    def point(lander: PrecisionLander, t: float) -> np.ndarray:
        """Expanding square around the guess: legs of 1, 1, 2, 2, 3, 3 ... times the spacing."""
        c = lander.config
        dist = (t - lander.state.search_t0_s) * c.search_speed_m_s
        pos = np.zeros(2)
        directions = ((1, 0), (0, 1), (-1, 0), (0, -1))
        k = 0
        while dist > 0:
            leg = c.search_leg_m * (k // 2 + 1)
            run = min(leg, dist)
            pos = pos + run * np.array(directions[k % 4], float)
            dist -= run
            k += 1
        return lander.guess[:2] + pos


class Tracking(Stage):
    """The marker was seen: guide on L (Algorithm 1); its vertical depends on how long ago.

    Seen lately (or below the blind height, where it cannot be), the descent profile; unseen
    for ``lost_hold_after_s``, the lost policy: hold, then climb, then give up.
    """

    def command(self, lander: PrecisionLander, tick: Tick) -> Command:
        c, st, s = lander.config, lander.state, tick.s
        estimate, height = tick.estimate_ned_m, tick.height_m
        assert estimate is not None and st.last_seen_t_s is not None
        error = estimate[:2] - s.position_ned_m[:2]
        v_ne = horizontal_velocity(
            c, error, s.velocity_ned_m_s[:2], s.yaw_rad, period_s=st.period_s
        )
        unseen = s.t_s - max(st.last_seen_t_s, st.candidate_seen_t_s)
        blind = height <= c.blind_height_m
        if tick.accepted or blind or unseen < c.lost_hold_after_s:
            v_d = self._descent(lander, tick, error)
            if not tick.accepted and blind:
                st.stage = LanderStage.DESCENDING  # the descent goes on, on the held estimate
        else:
            if st.stage is LanderStage.DESCENDING:  # lost just now (NED: larger down is lower)
                down = float(s.position_ned_m[2])
                st.lost_at_down_m = (
                    down if st.lost_at_down_m is None else max(st.lost_at_down_m, down)
                )
            if unseen >= c.lost_give_up_s:
                return lander.give_up(
                    tick,
                    f"marker lost for {unseen:.0f} s: position landing on the last estimate",
                    "marker_lost",
                )
            lost = Reacquiring if unseen >= c.lost_climb_after_s else Holding
            if st.stage is not lost.name:
                st.stage = lost.name
                lost.entered(lander, tick, unseen)
            v_d = lost.vertical_m_s(lander, tick)
        if tick.accepted and s.t_s - st.last_estimate_event_t_s >= c.estimate_event_interval_s:
            st.last_estimate_event_t_s = s.t_s
            tick.events.append(
                (
                    EventKind.LANDING_ESTIMATE,
                    f"marker estimate at {height:.1f} m",
                    lander.body(estimate, height),
                )
            )
        return Command(np.array([v_ne[0], v_ne[1], v_d]), with_fix=True)

    @staticmethod
    def _descent(lander: PrecisionLander, tick: Tick, error: np.ndarray) -> float:
        """The profile's descent speed, judged on the error now and ``gate_lookahead_s`` ahead."""
        c, st, height = lander.config, lander.state, tick.height_m
        ahead = error - tick.s.velocity_ned_m_s[:2] * c.gate_lookahead_s
        gate_error = max(float(np.hypot(*error)), float(np.hypot(*ahead)))
        v_d = descent_speed(c, gate_error, height, gate=st.gate_open)
        if v_d == 0.0 and height <= c.final_gate_height_m:
            st.gate_held_s += tick.dt_s
            if st.gate_held_s > c.gate_timeout_s:
                st.gate_open = False
                tick.events.append(
                    (
                        EventKind.LANDING_DECISION,
                        f"held off the pad for {st.gate_held_s:.0f} s near it: "
                        "finishing the descent regardless",
                        {"decision": "gate_timeout", "error_m": round(gate_error, 3)},
                    )
                )
                v_d = descent_speed(c, gate_error, height, gate=False)
        return v_d


class Descending(Tracking):
    name = LanderStage.DESCENDING

    def command(self, lander: PrecisionLander, tick: Tick) -> Command:
        if self._touched_down(lander, tick):
            lander.state.stage = LanderStage.TOUCHDOWN
            tick.events.append(
                (
                    EventKind.LANDING_DECISION,
                    "touchdown on the pad",
                    {"decision": "touchdown", **lander.body(tick.estimate_ned_m, tick.height_m)},
                )
            )
            return Command(Touchdown.press(lander), with_fix=True, touchdown=True)
        return super().command(lander, tick)

    @staticmethod
    def _touched_down(lander: PrecisionLander, tick: Tick) -> bool:
        """The range reads the pad where the profile would let the vehicle down (over the pad).

        A vehicle the gate holds a few centimetres above the ground, off the pad, reads the
        touchdown range now and then (the range finder's noise): taken as a touchdown, it stopped
        guiding and pressed down there, 0.44 m off. Over the pad such a reading is one.
        """
        c, s, estimate = lander.config, tick.s, tick.estimate_ned_m
        if s.range_m is None or not 0.0 < s.range_m <= c.touchdown_range_m or estimate is None:
            return False
        error = float(np.hypot(*(estimate[:2] - s.position_ned_m[:2])))
        return descent_speed(c, error, tick.height_m, gate=lander.state.gate_open) > 0.0


class Holding(Tracking):
    name = LanderStage.HOLDING

    @staticmethod
    def entered(lander: PrecisionLander, tick: Tick, unseen: float) -> None:
        estimate, height = tick.estimate_ned_m, tick.height_m
        tick.events.append(
            (EventKind.MARKER_LOST, f"marker lost at {height:.1f} m", lander.body(estimate, height))
        )
        tick.events.append(
            (
                EventKind.LANDING_DECISION,
                "marker lost: descent stopped, holding on the last estimate",
                {"decision": "hold", **lander.body(estimate, height)},
            )
        )

    @staticmethod
    def vertical_m_s(lander: PrecisionLander, tick: Tick) -> float:
        return 0.0


class Reacquiring(Tracking):
    name = LanderStage.REACQUIRING

    @staticmethod
    def entered(lander: PrecisionLander, tick: Tick, unseen: float) -> None:
        tick.events.append(
            (
                EventKind.LANDING_DECISION,
                f"marker lost for {unseen:.1f} s: climbing to reacquire",
                {"decision": "climb", **lander.body(tick.estimate_ned_m, tick.height_m)},
            )
        )

    @staticmethod
    def vertical_m_s(lander: PrecisionLander, tick: Tick) -> float:
        # No higher than the landing began: up there the pad was seen, higher it only shrinks.
        c, st = lander.config, lander.state
        assert st.lost_at_down_m is not None and st.start_down_m is not None
        ceiling = max(st.lost_at_down_m - c.max_climb_m, st.start_down_m)
        return -c.climb_m_s if float(tick.s.position_ned_m[2]) > ceiling else 0.0


class Touchdown(Stage):
    name = LanderStage.TOUCHDOWN
    final = True

    def command(self, lander: PrecisionLander, tick: Tick) -> Command:
        return Command(self.press(lander))  # until the autopilot sees the landing

    @staticmethod
    def press(lander: PrecisionLander) -> np.ndarray:
        return np.array([0.0, 0.0, lander.config.final_descent_m_s])


class PositionLanding(Stage):
    name = LanderStage.POSITION_LANDING
    final = True

    def command(self, lander: PrecisionLander, tick: Tick) -> Command:
        return Command(np.zeros(3))


STAGES: dict[LanderStage, Stage] = {
    stage.name: stage
    for stage in (
        Acquiring(),
        Searching(),
        Descending(),
        Holding(),
        Reacquiring(),
        Touchdown(),
        PositionLanding(),
    )
}
