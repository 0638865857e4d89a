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
Every decision is an event. The stages, one class each, and what they share: ``landing_stages.py``;
the geometry of a frame's fixes: ``landing_fixes.py``.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import cv2
import numpy as np

from drone_agent.vision.config import LandingConfig
from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.filters import make_filter
from drone_agent.vision.fisheye import CameraCalibration, rotation_from_rpy
from drone_agent.vision.geolocate import marker_geo
from drone_agent.vision.landing_fixes import MarkerFixes
from drone_agent.vision.landing_frame import LandingFrame
from drone_agent.vision.landing_stages import STAGES, Command, LanderStage, LanderState, Tick
from skydrop_contracts.enums import EventKind
from skydrop_contracts.geo import GeoPoint, LocalProjection

#: A longer gap between two samples is a pause (a stalled link), not the loop's period.
PERIOD_GAP_S = 2.0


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
    stage: LanderStage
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
        self.fixes = MarkerFixes(config, calibration)
        self.state = LanderState()

    @property
    def stage(self) -> LanderStage:
        return self.state.stage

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
        c, st = self.config, self.state
        s = replace(s, position_ned_m=self.frame.track(s.t_s, s.position_ned_m, s.velocity_ned_m_s))
        if seen is not None:
            seen = replace(
                seen, position_ned_m=self.frame.to_landing(seen.t_s, seen.position_ned_m)
            )
        events: list[LandingEvent] = []
        t = s.t_s
        if st.t0_s is None:
            st.t0_s, st.yaw_rad = t, s.yaw_rad
            st.start_down_m = float(s.position_ned_m[2])
        dt = t - st.last_t_s if st.last_t_s is not None else 0.0
        st.last_t_s = t
        if 0.0 < dt < PERIOD_GAP_S:  # a step on a repeated sample (dt 0) is not a new command
            st.period_s = dt if st.period_s is None else 0.8 * st.period_s + 0.2 * dt
        self.filter.predict(t, s.position_ned_m, s.velocity_ned_m_s)
        estimate = self.filter.estimate_ned_m
        target_down = float(estimate[2]) if estimate is not None else float(self.guess[2])
        height = self.fixes.height(s, target_down)
        tick = Tick(s, dt, height, estimate, False, None, events)
        stage = STAGES[st.stage]
        if stage.final:
            return self._step(tick, stage.command(self, tick))
        if t - st.t0_s > c.landing_timeout_s:  # the battery budgets the landing, not the pad
            return self._step(
                tick,
                self.give_up(
                    tick,
                    f"no touchdown in {c.landing_timeout_s:.0f} s: position landing on the last estimate",
                    "landing_timeout",
                ),
            )
        tick.accepted, tick.fix_ned_m = self._sense(
            s, seen, detections, candidates, target_down, height, estimate, events
        )
        tick.estimate_ned_m = self.filter.estimate_ned_m
        return self._step(tick, STAGES[st.stage].command(self, tick))

    def _sense(
        self,
        s: VehicleSample,
        seen: VehicleSample | None,
        detections: list[Detection],
        candidates: Sequence[Detection],
        target_down: float,
        height: float,
        estimate: np.ndarray | None,
        events: list[LandingEvent],
    ) -> tuple[bool, np.ndarray | None]:
        """This frame's fix into the filter, or its candidates keeping the marker tracked.

        Returns whether a fix was accepted, and the fix. A marker seen moves any stage to
        descending. Below the blind height the pad overfills the fisheye: a partial H's centroid
        is off by decimetres (Figure 7's spikes), so the descent finishes on the estimate held
        from above.
        """
        c, st, t = self.config, self.state, s.t_s
        fix = None
        at = s if seen is None else seen
        at_height = height if seen is None else self.fixes.height(at, target_down)
        if height > c.blind_height_m:
            tracking = st.stage in (LanderStage.DESCENDING, LanderStage.TOUCHDOWN)
            fix = self.fixes.fix(at, detections, at_height, estimate, tracking)
        accepted = fix is not None and self.filter.update(
            t, fix, height, None if seen is None else (seen.t_s, seen.position_ned_m)
        )
        lost = st.stage in (LanderStage.HOLDING, LanderStage.REACQUIRING)
        if (
            not accepted
            and height > c.blind_height_m
            and st.last_seen_t_s is not None
            and t - st.last_seen_t_s <= c.candidate_track_s
            and self.fixes.candidate_near(at, candidates, at_height, self.filter.estimate_ned_m)
        ):
            st.candidate_seen_t_s = t
            if lost or (not st.on_candidates and t - st.last_seen_t_s >= c.lost_hold_after_s):
                st.on_candidates = True
                st.stage = LanderStage.DESCENDING
                events.append(
                    (
                        EventKind.LANDING_DECISION,
                        f"marker not confirmed for {t - st.last_seen_t_s:.1f} s but seen: "
                        "descending on the estimate",
                        {"decision": "track_unconfirmed", **self.body(estimate, height)},
                    )
                )
        if accepted:
            if st.last_seen_t_s is None:
                events.append(
                    (EventKind.MARKER_DETECTED, "marker detected", self.body(fix, height))
                )
            elif lost:
                events.append(
                    (
                        EventKind.MARKER_REACQUIRED,
                        f"marker reacquired after {t - st.last_seen_t_s:.1f} s",
                        self.body(fix, height),
                    )
                )
            st.last_seen_t_s = t
            st.on_candidates = False
            st.stage = LanderStage.DESCENDING
            self.frame.start_odometry()
        return accepted, fix

    def give_up(self, tick: Tick, message: str, reason: str) -> Command:
        """To a position landing (on the estimate if any): the decision's event, a zero setpoint."""
        self.state.stage = LanderStage.POSITION_LANDING
        estimate = self.filter.estimate_ned_m
        tick.events.append(
            (
                EventKind.LANDING_DECISION,
                message,
                {
                    "decision": "position_land",
                    "reason": reason,
                    **self.body(estimate, tick.height_m),
                },
            )
        )
        return Command(np.zeros(3), give_up=True)

    def body(self, ned: np.ndarray | None, height: float) -> dict[str, Any]:
        """An event's figures: the height, and the position ``ned`` (landing frame) if any."""
        body: dict[str, Any] = {"height_m": round(height, 3)}
        if ned is not None:
            body.update(north_m=round(float(ned[0]), 3), east_m=round(float(ned[1]), 3))
            geo = self._geo(ned)
            if geo is not None:
                body.update(lat_deg=geo.lat, lon_deg=geo.lon, alt_amsl_m=round(geo.alt_amsl, 3))
        return body

    def _geo(self, ned: np.ndarray | None) -> GeoPoint | None:
        return (
            marker_geo(self.projection, ned)
            if (ned is not None and self.projection is not None)
            else None
        )

    def _step(self, tick: Tick, command: Command) -> LandingStep:
        st, s = self.state, tick.s
        estimate = self.filter.estimate_ned_m
        return LandingStep(
            velocity_ned_m_s=command.velocity_ned_m_s,
            yaw_rad=float(st.yaw_rad if st.yaw_rad is not None else s.yaw_rad),
            stage=st.stage,
            detected=tick.accepted if command.with_fix else False,
            estimate_ned_m=estimate,
            estimate_geo=self._geo(estimate),
            target_geo=None if estimate is None else self._geo(self.frame.to_navigation(estimate)),
            fix_ned_m=tick.fix_ned_m if command.with_fix else None,
            height_m=tick.height_m,
            offset_m=None
            if estimate is None
            else float(np.hypot(*(estimate[:2] - s.position_ned_m[:2]))),
            touchdown=command.touchdown or st.stage is LanderStage.TOUCHDOWN,
            give_up=command.give_up or st.stage is LanderStage.POSITION_LANDING,
            events=tick.events,
        )
