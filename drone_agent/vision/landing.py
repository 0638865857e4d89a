"""The vision precision landing: the paper's Algorithm 1 as a pure, stepped controller.

For the agent's precision-landing phase, every control step (``LandingConfig.
setpoint_rate_hz``, stream the result through MAVSDK offboard)::

    lander = PrecisionLander(config, calibration, target_guess_ned_m=np.zeros(3), reference=dp_n)
    sighting = detector.sight(frame)
    step = lander.update(sample, sighting.detections, candidates=sighting.candidates)
    vehicle.set_velocity_ned(*step.velocity_ned_m_s, yaw_rad=step.yaw_rad)
    for kind, message, body in step.events: emit(kind, message, **body)
    if step.give_up: position landing on step.target_geo or dp_n
    if step.touchdown: stop streaming, the vehicle is on the pad

Frames and units: NED metres about ``reference`` (a GeoPoint; the agent uses
dp_n, so ``target_guess_ned_m`` is (0, 0, 0) and estimates come back as lat/lon
in ``LandingStep.estimate_geo``); ``VehicleSample.position_ned_m`` is the
vehicle's centre of mass in that frame (the autopilot's: the lander re-expresses it in the
landing's own frame, ``landing_frame.py``, so that GPS wander does not move L; ``target_geo``
is L back in the autopilot's frame), ``R_ned_body`` rotates body FRD into
NED (``VehicleSample.from_euler`` builds it from roll/pitch/yaw), ``range_m`` is
the downward range finder's distance along the beam (None or invalid → the
height comes from the altitude against the target's altitude). The camera
frames and the mount are those of :mod:`drone_agent.vision.fisheye`.

Algorithm 1: ``L_tmp ← P.position()``; when the marker is detected
``L ← GeoLocation(P, C)`` and ``L_tmp ← L``, else ``L ← L_tmp`` (the last
estimate); ``V_cmd ← Guidance(L, P)``. Around it: the not-found policy over
dp_n (position landing, or an expanding-square search first), and the lost
policy during the descent (stop descending and hold on the last estimate,
climb to reacquire, finally give up to a position landing); below
``blind_height_m`` the pad overfills the fisheye, fixes are biased and not
used, and the descent goes on on the last estimate; a frame's candidates (boxes the
detector did not confirm) near the estimate keep the marker tracked without moving it.
Every decision is an event.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

import cv2
import numpy as np

from drone_agent.vision.config import LandingConfig, NotFoundPolicy
from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.filters import make_filter
from drone_agent.vision.fisheye import CameraCalibration, rotation_from_rpy
from drone_agent.vision.geolocate import (
    GeolocationError,
    lens_height_from_range,
    lens_position_ned,
    marker_geo,
    relative_position,
)
from drone_agent.vision.guidance import descent_speed, horizontal_velocity
from drone_agent.vision.landing_frame import LandingFrame
from skydrop_contracts.enums import EventKind
from skydrop_contracts.geo import GeoPoint, LocalProjection

#: A longer gap between two samples is a pause (a stalled link), not the loop's period.
PERIOD_GAP_S = 2.0


class LandingPhase(StrEnum):
    ACQUIRING = "acquiring"  # over the point, marker not seen yet
    SEARCHING = "searching"  # flying the search pattern
    DESCENDING = "descending"  # tracking the marker down
    HOLDING = "holding"  # marker lost: height held on the last estimate
    REACQUIRING = "reacquiring"  # marker lost: climbing to see it again
    TOUCHDOWN = "touchdown"  # on the pad
    POSITION_LANDING = "position_landing"  # vision gave up: the agent lands by position


@dataclass(frozen=True)
class VehicleSample:
    """The vehicle at one control step (see the module docstring for frames)."""

    t_s: float
    position_ned_m: np.ndarray
    velocity_ned_m_s: np.ndarray
    R_ned_body: np.ndarray  # noqa: N815
    range_m: float | None = None

    @classmethod
    def from_euler(
        cls,
        t_s: float,
        position_ned_m: np.ndarray | tuple[float, float, float],
        velocity_ned_m_s: np.ndarray | tuple[float, float, float],
        roll_rad: float,
        pitch_rad: float,
        yaw_rad: float,
        range_m: float | None = None,
    ) -> VehicleSample:
        return cls(
            t_s,
            np.asarray(position_ned_m, float),
            np.asarray(velocity_ned_m_s, float),
            rotation_from_rpy(roll_rad, pitch_rad, yaw_rad),
            range_m,
        )

    @classmethod
    def from_geo(
        cls,
        t_s: float,
        position: GeoPoint,
        reference: GeoPoint,
        velocity_ned_m_s: tuple[float, float, float],
        attitude_rpy_rad: tuple[float, float, float],
        range_m: float | None = None,
    ) -> VehicleSample:
        """From telemetry: a GeoPoint position re-expressed about the lander's reference."""
        ned = LocalProjection.at(reference).to_ned(position)
        return cls.from_euler(
            t_s,
            (ned.north_m, ned.east_m, ned.down_m),
            velocity_ned_m_s,
            *attitude_rpy_rad,
            range_m=range_m,
        )

    @property
    def yaw_rad(self) -> float:
        return math.atan2(self.R_ned_body[1, 0], self.R_ned_body[0, 0])

    def towards(self, later: VehicleSample, fraction: float) -> VehicleSample:
        """The vehicle ``fraction`` (0–1) of the way from this sample to ``later``.

        Telemetry comes at the control rate, frames in between: geolocation wants the attitude
        and position at the exposure, not at the sample before it (at 2.5 m/s a 20 ms old pose
        is 5 cm off, and a 10°/s roll tilts the ray by 0.2°). Linear in time, position and
        velocity; the rotation turns about its one axis (a slerp).
        """
        w = min(max(fraction, 0.0), 1.0)
        turn, _ = cv2.Rodrigues(self.R_ned_body.T @ later.R_ned_body)
        partial, _ = cv2.Rodrigues(turn * w)
        if self.range_m is not None and later.range_m is not None:
            range_m: float | None = self.range_m + w * (later.range_m - self.range_m)
        else:
            range_m = self.range_m if w < 0.5 else later.range_m
        return VehicleSample(
            self.t_s + w * (later.t_s - self.t_s),
            self.position_ned_m + w * (later.position_ned_m - self.position_ned_m),
            self.velocity_ned_m_s + w * (later.velocity_ned_m_s - self.velocity_ned_m_s),
            self.R_ned_body @ partial,
            range_m,
        )


LandingEvent = tuple[EventKind, str, dict[str, Any]]


@dataclass(frozen=True)
class LandingStep:
    velocity_ned_m_s: np.ndarray  # setpoint to stream (down positive)
    yaw_rad: float  # heading setpoint: the heading the landing started with
    phase: LandingPhase
    detected: bool  # a usable detection in this step's frame
    estimate_ned_m: np.ndarray | None  # L: the filtered (or latest) estimate, landing frame
    estimate_geo: GeoPoint | None  # the same in lat/lon/AMSL, when a reference was given
    fix_ned_m: np.ndarray | None  # this frame's own GeoLocation, None when not seen
    height_m: float | None  # lens height above the pad used for the fix
    #: Horizontal distance from the vehicle to the estimate: where the camera puts the marker
    #: relative to the vehicle, with no GPS error in it when the filter is the relative one.
    offset_m: float | None = None
    touchdown: bool = False
    give_up: bool = False  # land by position (on target_geo if any, else dp_n)
    events: list[LandingEvent] = field(default_factory=list)
    #: L in the autopilot's frame now: where a position landing on the estimate flies.
    target_geo: GeoPoint | None = None

    @property
    def done(self) -> bool:
        return self.touchdown or self.give_up


class PrecisionLander:
    #: Consecutive far-off fixes after which they are believed (the first lock was a false one).
    JUMPS_TO_ACCEPT = 10

    def __init__(
        self,
        config: LandingConfig,
        calibration: CameraCalibration,
        target_guess_ned_m: np.ndarray | tuple[float, float, float],
        reference: GeoPoint | None = None,
    ) -> None:
        self.config = config
        self.calibration = calibration
        self.guess = np.asarray(target_guess_ned_m, np.float64)
        self.projection = LocalProjection.at(reference) if reference is not None else None
        self.filter = make_filter(config)
        self.frame = LandingFrame(config.frame)
        self.phase = LandingPhase.ACQUIRING
        self._t0: float | None = None
        self._yaw: float | None = None
        self._last_seen_t: float | None = None
        self._start_down: float | None = None  # where the landing began: the climbs' ceiling
        # The lowest point the marker was lost at: a sighting during a climb does not move it up,
        # or a pad seen in one frame of ten would ratchet the vehicle ever higher.
        self._lost_at_down: float | None = None
        self._search_t0 = 0.0
        self._last_estimate_event_t = -math.inf
        self._jumps = 0
        self._candidate_seen_t = -math.inf  # the last candidate near the estimate
        self._on_candidates = False  # candidates alone keep the marker tracked (event sent)
        self._last_t: float | None = None
        self._period_s: float | None = None  # the control period in the vehicle's time
        self._gate_held_s = 0.0  # time the gates held the height within final_gate_height_m
        self._gate_open = True

    # ----------------------------------------------------------------- helpers

    def _height(self, s: VehicleSample, target_down: float) -> float:
        """Lens height above the pad: the range finder (tilt corrected) when it agrees with the
        altitude above the target, else that altitude.

        Off the roof's edge the beam meets the ground a storey below (or a parapet above the
        pad): a geolocation at that height puts the marker metres away.
        """
        c = self.config
        by_altitude = float(
            target_down - lens_position_ned(self.calibration, s.position_ned_m, s.R_ned_body)[2]
        )
        if s.range_m is not None and math.isfinite(s.range_m) and 0.0 < s.range_m <= c.max_range_m:
            by_range = lens_height_from_range(
                self.calibration, s.range_m, s.R_ned_body, c.rangefinder_position_body_m
            )
            if abs(by_range - by_altitude) <= c.range_agreement_m + 0.1 * abs(by_altitude):
                return by_range
        return by_altitude

    def _touched_down(self, s: VehicleSample, estimate: np.ndarray | None, height: float) -> bool:
        """The range reads the pad where the profile would let the vehicle down (over the pad).

        A vehicle the gate holds a few centimetres above the ground, off the pad, reads the
        touchdown range now and then (the range finder's noise): taken as a touchdown, it stopped
        guiding and pressed down there, 0.44 m off. Over the pad such a reading is one.
        """
        c = self.config
        if s.range_m is None or not 0.0 < s.range_m <= c.touchdown_range_m:
            return False
        if self.phase is not LandingPhase.DESCENDING or estimate is None:
            return False
        error = float(np.hypot(*(estimate[:2] - s.position_ned_m[:2])))
        return descent_speed(c, error, height, gate=self._gate_open) > 0.0

    def _fix(
        self, s: VehicleSample, detections: list[Detection], height: float
    ) -> np.ndarray | None:
        """GeoLocation of the best usable detection (nearest the estimate when tracking)."""
        estimate = self.filter.estimate_ned_m
        lens = lens_position_ned(self.calibration, s.position_ned_m, s.R_ned_body)
        best: tuple[float, np.ndarray] | None = None
        for d in detections:
            if d.score < self.config.min_score:
                continue
            try:
                fix = lens + relative_position(
                    self.calibration, d.center_px, s.R_ned_body, height, d.outline_px
                )
            except GeolocationError:
                continue
            rank = -d.score if estimate is None else float(np.hypot(*(fix[:2] - estimate[:2])))
            if best is None or rank < best[0]:
                best = (rank, fix)
        if best is None:
            return None
        if (
            estimate is not None
            and best[0] > self.config.max_jump_m + 0.1 * height
            and self._tracking()
        ):
            self._jumps += 1  # far from the estimate: a false detection, unless it keeps coming
            if self._jumps < self.JUMPS_TO_ACCEPT:
                return None
        self._jumps = 0
        return best[1]

    def _candidate_near(
        self, s: VehicleSample, candidates: Sequence[Detection], height: float
    ) -> bool:
        """Whether a candidate geolocates within ``candidate_gate_m`` (+5 % of the height) of L."""
        c = self.config
        estimate = self.filter.estimate_ned_m
        if estimate is None:
            return False
        lens = lens_position_ned(self.calibration, s.position_ned_m, s.R_ned_body)
        for d in candidates:
            if d.score < c.candidate_min_score:
                continue
            try:
                fix = lens + relative_position(self.calibration, d.center_px, s.R_ned_body, height)
            except GeolocationError:
                continue
            if np.hypot(*(fix[:2] - estimate[:2])) <= c.candidate_gate_m + 0.05 * height:
                return True
        return False

    def _tracking(self) -> bool:
        return self.phase in (LandingPhase.DESCENDING, LandingPhase.TOUCHDOWN)

    def _geo(self, ned: np.ndarray | None) -> GeoPoint | None:
        return (
            marker_geo(self.projection, ned)
            if (ned is not None and self.projection is not None)
            else None
        )

    def _search_point(self, t: float) -> np.ndarray:
        """Expanding square around the guess: legs of 1, 1, 2, 2, 3, 3 ... times the spacing."""
        c = self.config
        dist = (t - self._search_t0) * c.search_speed_m_s
        pos = np.zeros(2)
        directions = ((1, 0), (0, 1), (-1, 0), (0, -1))
        k = 0
        while dist > 0:
            leg = c.search_leg_m * (k // 2 + 1)
            run = min(leg, dist)
            pos = pos + run * np.array(directions[k % 4], float)
            dist -= run
            k += 1
        return self.guess[:2] + pos

    # ----------------------------------------------------------------- the step

    def update(
        self,
        s: VehicleSample,
        detections: list[Detection],
        seen: VehicleSample | None = None,
        candidates: Sequence[Detection] = (),
    ) -> LandingStep:
        """One control step with the vehicle ``s`` now and this step's detections.

        ``seen``: the vehicle when the detections' frame was taken, if not now (a detector that
        lags the control loop). The fix is geolocated from that pose and the filter told so (the
        relative one carries the offset seen then to now by the velocity); the rest of the step
        runs on ``s``, since a step run on the old pose would steer from where the vehicle was.
        Both are samples in the autopilot's frame.

        ``candidates``: the frame's unconfirmed boxes (``Sighting.candidates``). One that puts
        the marker near the estimate, within ``candidate_track_s`` of the last detection, keeps
        the marker tracked (the descent goes on, on the estimate held from above) but never
        moves the estimate: the verifier fails some pads close up, and their boxes' centres
        can be decimetres off.
        """
        c = self.config
        s = replace(s, position_ned_m=self.frame.track(s.t_s, s.position_ned_m, s.velocity_ned_m_s))
        if seen is not None:
            seen = replace(
                seen, position_ned_m=self.frame.to_landing(seen.t_s, seen.position_ned_m)
            )
        events: list[LandingEvent] = []
        t = s.t_s
        if self._t0 is None:
            self._t0, self._yaw = t, s.yaw_rad
            self._start_down = float(s.position_ned_m[2])
        assert self._yaw is not None
        dt = t - self._last_t if self._last_t is not None else 0.0
        self._last_t = t
        if 0.0 < dt < PERIOD_GAP_S:  # a step on a repeated sample (dt 0) is not a new command
            self._period_s = dt if self._period_s is None else 0.8 * self._period_s + 0.2 * dt
        self.filter.predict(t, s.position_ned_m, s.velocity_ned_m_s)
        estimate = self.filter.estimate_ned_m
        target_down = float(estimate[2]) if estimate is not None else float(self.guess[2])
        height = self._height(s, target_down)
        if (
            self.phase is LandingPhase.TOUCHDOWN
        ):  # keep pressing gently until the autopilot sees the landing
            return self._step(
                s, np.array([0.0, 0.0, c.final_descent_m_s]), False, None, height, events
            )
        if self.phase is LandingPhase.POSITION_LANDING:
            return self._step(s, np.zeros(3), False, None, height, events)
        if t - self._t0 > c.landing_timeout_s:  # the battery budgets the landing, not the pad
            return self._give_up(
                s,
                height,
                events,
                f"no touchdown in {c.landing_timeout_s:.0f} s: position landing on the last estimate",
                "landing_timeout",
            )

        # Below the blind height the pad overfills the fisheye: a partial H's centroid is off by
        # decimetres (Figure 7's spikes), so the descent finishes on the estimate held from above.
        fix = None
        at = s if seen is None else seen
        at_height = height if seen is None else self._height(at, target_down)
        if height > c.blind_height_m:
            fix = self._fix(at, detections, at_height)
        accepted = fix is not None and self.filter.update(
            t, fix, height, None if seen is None else (seen.t_s, seen.position_ned_m)
        )
        if (
            not accepted
            and height > c.blind_height_m
            and self._last_seen_t is not None
            and t - self._last_seen_t <= c.candidate_track_s
            and self._candidate_near(at, candidates, at_height)
        ):
            self._candidate_seen_t = t
            lost = self.phase in (LandingPhase.HOLDING, LandingPhase.REACQUIRING)
            if lost or (not self._on_candidates and t - self._last_seen_t >= c.lost_hold_after_s):
                self._on_candidates = True
                self.phase = LandingPhase.DESCENDING
                events.append(
                    (
                        EventKind.LANDING_DECISION,
                        f"marker not confirmed for {t - self._last_seen_t:.1f} s but seen: "
                        "descending on the estimate",
                        {"decision": "track_unconfirmed", **self._body(estimate, height)},
                    )
                )
        if accepted:
            if self._last_seen_t is None:
                events.append(
                    (EventKind.MARKER_DETECTED, "marker detected", self._body(fix, height))
                )
            elif self.phase in (LandingPhase.HOLDING, LandingPhase.REACQUIRING):
                events.append(
                    (
                        EventKind.MARKER_REACQUIRED,
                        f"marker reacquired after {t - self._last_seen_t:.1f} s",
                        self._body(fix, height),
                    )
                )
            self._last_seen_t = t
            self._on_candidates = False
            self.phase = LandingPhase.DESCENDING
            self.frame.start_odometry()
        estimate = self.filter.estimate_ned_m

        if self._touched_down(s, estimate, height):
            self.phase = LandingPhase.TOUCHDOWN
            events.append(
                (
                    EventKind.LANDING_DECISION,
                    "touchdown on the pad",
                    {"decision": "touchdown", **self._body(estimate, height)},
                )
            )
            return self._step(
                s,
                np.array([0.0, 0.0, c.final_descent_m_s]),
                accepted,
                fix,
                height,
                events,
                touchdown=True,
            )

        if self._last_seen_t is None:
            return self._not_found(s, height, events)

        assert estimate is not None
        # Algorithm 1: guide on L (this frame's fix folded in, or the last estimate).
        error = estimate[:2] - s.position_ned_m[:2]
        v_ne = horizontal_velocity(
            c, error, s.velocity_ned_m_s[:2], s.yaw_rad, period_s=self._period_s
        )
        unseen = t - max(self._last_seen_t, self._candidate_seen_t)
        if accepted or height <= c.blind_height_m or unseen < c.lost_hold_after_s:
            v_d = self._descent(s, error, height, dt, events)
            if (
                not accepted
                and height <= c.blind_height_m
                and self.phase is not LandingPhase.DESCENDING
            ):
                self.phase = LandingPhase.DESCENDING
        else:
            v_d = self._lost(s, unseen, height, estimate, events)
            if self.phase is LandingPhase.POSITION_LANDING:
                return self._step(s, np.zeros(3), False, None, height, events, give_up=True)
        if accepted and t - self._last_estimate_event_t >= c.estimate_event_interval_s:
            self._last_estimate_event_t = t
            events.append(
                (
                    EventKind.LANDING_ESTIMATE,
                    f"marker estimate at {height:.1f} m",
                    self._body(estimate, height),
                )
            )
        return self._step(s, np.array([v_ne[0], v_ne[1], v_d]), accepted, fix, height, events)

    def _descent(
        self,
        s: VehicleSample,
        error: np.ndarray,
        height: float,
        dt: float,
        events: list[LandingEvent],
    ) -> float:
        """The profile's descent speed, judged on the error now and ``gate_lookahead_s`` ahead."""
        c = self.config
        ahead = error - s.velocity_ned_m_s[:2] * c.gate_lookahead_s
        gate_error = max(float(np.hypot(*error)), float(np.hypot(*ahead)))
        v_d = descent_speed(c, gate_error, height, gate=self._gate_open)
        if v_d == 0.0 and height <= c.final_gate_height_m:
            self._gate_held_s += dt
            if self._gate_held_s > c.gate_timeout_s:
                self._gate_open = False
                events.append(
                    (
                        EventKind.LANDING_DECISION,
                        f"held off the pad for {self._gate_held_s:.0f} s near it: "
                        "finishing the descent regardless",
                        {"decision": "gate_timeout", "error_m": round(gate_error, 3)},
                    )
                )
                v_d = descent_speed(c, gate_error, height, gate=False)
        return v_d

    def _not_found(
        self, s: VehicleSample, height: float, events: list[LandingEvent]
    ) -> LandingStep:
        c = self.config
        assert self._t0 is not None
        waited = s.t_s - self._t0
        if self.phase is LandingPhase.ACQUIRING and waited > c.acquire_timeout_s:
            if c.not_found_policy is NotFoundPolicy.SEARCH:
                self.phase = LandingPhase.SEARCHING
                self._search_t0 = s.t_s
                events.append(
                    (
                        EventKind.LANDING_DECISION,
                        f"marker not found in {waited:.0f} s: searching around the point",
                        {"decision": "search", "reason": "marker_not_found"},
                    )
                )
            else:
                return self._give_up(
                    s,
                    height,
                    events,
                    f"marker not found in {waited:.0f} s: position landing on the point",
                    "marker_not_found",
                )
        if self.phase is LandingPhase.SEARCHING and s.t_s - self._search_t0 > c.search_timeout_s:
            return self._give_up(
                s,
                height,
                events,
                "marker not found by the search: position landing on the point",
                "search_failed",
            )
        goal = self._search_point(s.t_s) if self.phase is LandingPhase.SEARCHING else self.guess[:2]
        limit = c.search_speed_m_s if self.phase is LandingPhase.SEARCHING else None
        v_ne = horizontal_velocity(
            c, goal - s.position_ned_m[:2], s.velocity_ned_m_s[:2], s.yaw_rad, limit, self._period_s
        )
        return self._step(s, np.array([v_ne[0], v_ne[1], 0.0]), False, None, height, events)

    def _lost(
        self,
        s: VehicleSample,
        unseen: float,
        height: float,
        estimate: np.ndarray,
        events: list[LandingEvent],
    ) -> float:
        """Down speed while the marker is unseen above the blind height; moves the phase on."""
        c = self.config
        if self.phase is LandingPhase.DESCENDING:  # lost just now (NED: larger down is lower)
            down = float(s.position_ned_m[2])
            self._lost_at_down = (
                down if self._lost_at_down is None else max(self._lost_at_down, down)
            )
        if unseen >= c.lost_give_up_s:
            self._give_up(
                s,
                height,
                events,
                f"marker lost for {unseen:.0f} s: position landing on the last estimate",
                "marker_lost",
            )
            return 0.0
        if unseen >= c.lost_climb_after_s:
            if self.phase is not LandingPhase.REACQUIRING:
                self.phase = LandingPhase.REACQUIRING
                events.append(
                    (
                        EventKind.LANDING_DECISION,
                        f"marker lost for {unseen:.1f} s: climbing to reacquire",
                        {"decision": "climb", **self._body(estimate, height)},
                    )
                )
            # No higher than the landing began: up there the pad was seen, higher it only shrinks.
            assert self._lost_at_down is not None and self._start_down is not None
            ceiling = max(self._lost_at_down - c.max_climb_m, self._start_down)
            return -c.climb_m_s if float(s.position_ned_m[2]) > ceiling else 0.0
        if self.phase is not LandingPhase.HOLDING:
            self.phase = LandingPhase.HOLDING
            events.append(
                (
                    EventKind.MARKER_LOST,
                    f"marker lost at {height:.1f} m",
                    self._body(estimate, height),
                )
            )
            events.append(
                (
                    EventKind.LANDING_DECISION,
                    "marker lost: descent stopped, holding on the last estimate",
                    {"decision": "hold", **self._body(estimate, height)},
                )
            )
        return 0.0

    def _give_up(
        self, s: VehicleSample, height: float, events: list[LandingEvent], message: str, reason: str
    ) -> LandingStep:
        self.phase = LandingPhase.POSITION_LANDING
        estimate = self.filter.estimate_ned_m
        events.append(
            (
                EventKind.LANDING_DECISION,
                message,
                {"decision": "position_land", "reason": reason, **self._body(estimate, height)},
            )
        )
        return self._step(s, np.zeros(3), False, None, height, events, give_up=True)

    def _body(self, ned: np.ndarray | None, height: float) -> dict[str, Any]:
        body: dict[str, Any] = {"height_m": round(height, 3)}
        if ned is not None:
            body.update(north_m=round(float(ned[0]), 3), east_m=round(float(ned[1]), 3))
            geo = self._geo(ned)
            if geo is not None:
                body.update(lat_deg=geo.lat, lon_deg=geo.lon, alt_amsl_m=round(geo.alt_amsl, 3))
        return body

    def _step(
        self,
        s: VehicleSample,
        velocity: np.ndarray,
        detected: bool,
        fix: np.ndarray | None,
        height: float,
        events: list[LandingEvent],
        touchdown: bool = False,
        give_up: bool = False,
    ) -> LandingStep:
        estimate = self.filter.estimate_ned_m
        return LandingStep(
            velocity_ned_m_s=velocity,
            yaw_rad=float(self._yaw if self._yaw is not None else s.yaw_rad),
            phase=self.phase,
            detected=detected,
            estimate_ned_m=estimate,
            estimate_geo=self._geo(estimate),
            target_geo=None if estimate is None else self._geo(self.frame.to_navigation(estimate)),
            fix_ned_m=fix,
            height_m=height,
            offset_m=None
            if estimate is None
            else float(np.hypot(*(estimate[:2] - s.position_ned_m[:2]))),
            touchdown=touchdown or self.phase is LandingPhase.TOUCHDOWN,
            give_up=give_up or self.phase is LandingPhase.POSITION_LANDING,
            events=events,
        )
