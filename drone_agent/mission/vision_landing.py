"""The vision landing as the mission phases use it: one ``LandingRun`` per landing attempt.

``VisionLanding`` holds what lasts (the camera, the calibration, the landing
configuration); ``begin`` starts an attempt over a point (dp_n, or dp_1 at
home). A run detects frames in its own task, as fast as the detector goes and
always on the newest frame, each paired with the vehicle state at the moment
it was taken (the attitude at the frame is what geolocation needs). Every
control step feeds ``PrecisionLander`` (drone_agent/vision/landing.py, the
paper's Algorithm 1 with the not-found and lost policies) either the newest
detected frame or, without one, the current state alone (the last estimate
is kept). The phase streams the step's velocity through offboard and emits
the step's events.

Two clocks: the lander runs on the vehicle's own time (the autopilot's
``time_boot``, ``VehicleState.time_boot_s``), because its filter dead-reckons
with the vehicle's velocity and its timers count frames of the vehicle's
motion; a simulator running faster than real time speeds that clock up with
the vehicle. Frames are paired with vehicle states by the agent's monotonic
clock, the one frames are stamped with.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import structlog

from drone_agent.vision.config import LandingConfig, NotFoundPolicy
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.landing import LandingStep, PrecisionLander, VehicleSample
from drone_agent.vision.sources import SourceError
from skydrop_contracts.geo import GeoPoint, distance_m

from ..camera import Camera, Picture
from ..vehicle.base import VehicleState

log = structlog.get_logger(__name__)

#: Landing estimates reported while descending: one per this drop in height ...
ESTIMATE_EVERY_M = 0.5
#: ... and, below the paper's 0.5 m reference band, at most this often.
ESTIMATE_LOW_EVERY_S = 0.2
REFERENCE_HEIGHT_M = 0.5
#: Frames in a row without the marker before it counts as lost (see ``_measure_frame_period``).
LOST_FRAMES = 3.0
#: Vehicle states kept to pair a frame with the pose it was taken in (3 s at 100 Hz).
HISTORY_SAMPLES = 300


def vehicle_sample(st: VehicleState, reference: GeoPoint, t_s: float) -> VehicleSample | None:
    """The lander's view of the vehicle, about ``reference``; None until telemetry has it all."""
    if st.position is None or st.vel_ned_m_s is None or st.attitude_rpy_rad is None:
        return None
    return VehicleSample.from_geo(
        t_s, st.position, reference, st.vel_ned_m_s, st.attitude_rpy_rad, st.range_m
    )


@dataclass(frozen=True, slots=True)
class _Detected:
    sample: VehicleSample
    detections: list[Any]
    candidates: list[Any]


class LandingRun:
    def __init__(
        self,
        camera: Camera,
        lander: PrecisionLander,
        reference: GeoPoint,
        state: Callable[[], VehicleState],
        clock: Callable[[], float],
        camera_latency_s: float = 0.0,
    ) -> None:
        self.camera = camera
        self.lander = lander
        self.reference = reference
        self._state = state
        self._clock = clock
        self._latency_s = camera_latency_s
        self._history: deque[tuple[float, VehicleSample]] = deque(maxlen=HISTORY_SAMPLES)
        self._pending: _Detected | None = None
        self._task: asyncio.Task[None] | None = None
        self._stopping = False
        self._config = lander.config
        self._last_frame_at: float | None = None
        #: Mean time between detected frames in vehicle time (None before the second).
        self.frame_period_s: float | None = None
        self._watch: contextlib.AbstractAsyncContextManager[Any] | None = None
        self.camera_error: str | None = None
        self.started_at = clock()
        self.frames = 0
        self.frames_detected = 0
        #: Detected frames by the test that made the frame's best detection (``Detection.source``).
        self.fixes_by_detector: Counter[str] = Counter()
        self.first_detection_height_m: float | None = None
        #: At the first touchdown step (the range finder on the pad): the marker's distance from
        #: the vehicle (the lander's view), where the autopilot had the vehicle and L. They do not
        #: move after; PX4 says landed seconds later (three of ground contact, more in offboard),
        #: while its estimate, and the landing frame with it, go on moving by centimetres a second.
        self.touchdown_offset_m: float | None = None
        self.touchdown_position: GeoPoint | None = None
        self.touchdown_target: GeoPoint | None = None  # the marker estimate L then
        self._estimates: list[tuple[float, np.ndarray]] = []  # (height, estimate NED) per step
        self._last_estimate_height = math.inf
        self._last_estimate_t = -math.inf

    # ----------------------------------------------------------------- lifetime

    async def start(self) -> None:
        self._watch = self.camera.watching()
        source = await self._watch.__aenter__()
        self._task = asyncio.create_task(self._detect_frames(source), name="landing-vision")

    async def stop(self) -> None:
        self._stopping = True
        task, self._task = self._task, None
        while task is not None and not task.done():
            # Cancel until it takes: Python 3.11's wait_for (inside the source's read) can swallow a
            # cancellation that lands as a frame arrives, and the phase must never wait on the camera.
            task.cancel()
            await asyncio.wait({task}, timeout=0.2)
        if self._watch is not None:
            await self._watch.__aexit__(None, None, None)
            self._watch = None

    async def _detect_frames(self, source: Any) -> None:
        try:
            while not self._stopping:
                frame = await source.read(2.0)  # the newest frame: older ones were replaced
                if frame is None:
                    continue
                look = await self.camera.detect(frame)
                # Paired once detected: the vehicle has been sampled past the exposure by then (or
                # is sampled now), so its pose can be interpolated to the exposure.
                sample = self._sample_at_exposure(frame.t_s, frame.stamped)
                if sample is None:
                    continue
                self.frames += 1
                self._pending = _Detected(sample, look.detections, look.candidates)
                self._measure_frame_period(sample.t_s)
        except SourceError as exc:
            self.camera_error = str(exc)
            log.error("camera failed during a landing", error=self.camera_error)

    # ----------------------------------------------------------------- control

    def sample(self) -> VehicleSample | None:
        """The vehicle now, on its own clock (the agent's when the autopilot reports none)."""
        st = self._state()
        t_s = st.time_boot_s if st.time_boot_s is not None else self._clock()
        sample = vehicle_sample(st, self.reference, t_s)
        if sample is not None:
            self._history.append((time.monotonic(), sample))
        return sample

    def _sample_at_exposure(self, frame_t_s: float, stamped: bool) -> VehicleSample | None:
        """The vehicle as it was when the frame was taken: the attitude then is what geolocation needs.

        Interpolated between the vehicle states sampled on either side of it: the control steps'
        and, for a frame newer than all of them, the state now.

        ``frame_t_s`` is the frame's monotonic time: when it was taken (``stamped``), else when it
        arrived, ``camera_latency_s`` after it was taken.
        """
        taken_at = frame_t_s if stamped else frame_t_s - self._latency_s
        if not self._history or self._history[-1][0] < taken_at:
            self.sample()  # the vehicle now, after the exposure: a pose to interpolate toward
        before: tuple[float, VehicleSample] | None = None
        for wall_s, s in self._history:  # oldest first
            if wall_s > taken_at:
                if before is None:
                    return s
                fraction = (taken_at - before[0]) / max(wall_s - before[0], 1e-9)
                return before[1].towards(s, fraction)
            before = (wall_s, s)
        return before[1] if before is not None else None

    def _measure_frame_period(self, now: float) -> None:
        """How often a detected frame comes; the lost-marker timers are scaled to it.

        ``PrecisionLander`` counts "unseen" from the last detection, so with a detector
        slower than ``lost_hold_after_s / LOST_FRAMES`` every gap between two frames would
        read as a lost marker: the descent would stop and start at each frame. Lost means
        ``LOST_FRAMES`` frames in a row without the marker, however fast the camera is.
        ``now``: the frame's time on the lander's (the vehicle's) clock.
        """
        if self._last_frame_at is not None:
            dt = now - self._last_frame_at
            self.frame_period_s = (
                dt if self.frame_period_s is None else 0.8 * self.frame_period_s + 0.2 * dt
            )
        self._last_frame_at = now
        if self.frame_period_s is None:
            return
        c = self._config
        hold = max(c.lost_hold_after_s, LOST_FRAMES * self.frame_period_s)
        if abs(hold - self.lander.config.lost_hold_after_s) > 0.2 * hold:
            self.lander.config = c.model_copy(
                update={
                    "lost_hold_after_s": hold,
                    "lost_climb_after_s": max(
                        c.lost_climb_after_s, hold + c.lost_climb_after_s - c.lost_hold_after_s
                    ),
                }
            )

    def step(self, now: VehicleSample) -> LandingStep:
        """One control step on ``now``, with the newest detected frame's detections if one came.

        Those are geolocated from the pose the frame was taken in (``PrecisionLander.update``).
        """
        pending, self._pending = self._pending, None
        if pending is None:
            step = self.lander.update(now, [])
        else:
            step = self.lander.update(
                now, pending.detections, seen=pending.sample, candidates=pending.candidates
            )
        if step.detected:
            self.frames_detected += 1
            if pending is not None and pending.detections:
                best = pending.detections[0]
                self.fixes_by_detector[
                    getattr(best, "source", "") or self.camera.detector.name
                ] += 1
            if self.first_detection_height_m is None and step.height_m is not None:
                self.first_detection_height_m = step.height_m
        if step.estimate_ned_m is not None and step.height_m is not None:
            self._estimates.append((step.height_m, step.estimate_ned_m[:2].copy()))
        if step.touchdown and self.touchdown_position is None:
            self.touchdown_offset_m = step.offset_m
            self.touchdown_position = self._state().position
            self.touchdown_target = step.target_geo
        return step

    def estimate_report(self, step: LandingStep) -> dict[str, Any] | None:
        """A ``landing_estimate`` body when one is due: every 0.5 m of descent, often near the pad.

        The UI's Figure 7 plots these against the mean of those below 0.5 m (the paper's reference).
        """
        if step.estimate_geo is None or step.height_m is None or step.estimate_ned_m is None:
            return None
        h, t = step.height_m, self._clock()
        due = (
            h <= self._last_estimate_height - ESTIMATE_EVERY_M
            if h > REFERENCE_HEIGHT_M
            else t - self._last_estimate_t >= ESTIMATE_LOW_EVERY_S
        )
        if not due:
            return None
        self._last_estimate_height, self._last_estimate_t = h, t
        return {
            "lat_deg": step.estimate_geo.lat,
            "lon_deg": step.estimate_geo.lon,
            "alt_amsl_m": round(step.estimate_geo.alt_amsl, 3),
            "height_m": round(h, 3),
            "north_m": round(float(step.estimate_ned_m[0]), 3),
            "east_m": round(float(step.estimate_ned_m[1]), 3),
            "detected": step.detected,
            "phase": step.stage.value,  # the wire keeps the name "phase"
        }

    def result(self, landed_at: GeoPoint | None, estimate: GeoPoint | None) -> dict[str, Any]:
        """The landing figures at touchdown (a ``landing_result`` body)."""
        c = self.lander.config
        body: dict[str, Any] = {
            "method": "vision",
            "detector": self.camera.detector.name,
            "profile": c.profile.value,
            "filter": c.filter.value,
            "duration_s": round(self._clock() - self.started_at, 1),
            "frames": self.frames,
            "frame_period_s": None
            if self.frame_period_s is None
            else round(self.frame_period_s, 3),
            "frames_detected": self.frames_detected,
            "fixes_by_detector": dict(self.fixes_by_detector),
            "detection_rate": round(self.frames_detected / self.frames, 3) if self.frames else None,
            "first_detection_height_m": None
            if self.first_detection_height_m is None
            else round(self.first_detection_height_m, 2),
            "paper_rmse_m": self._paper_rmse(),
        }
        if estimate is not None:
            body.update(
                estimate_lat_deg=estimate.lat,
                estimate_lon_deg=estimate.lon,
                estimate_from_point_m=round(distance_m(estimate, self.reference), 3),
            )
            if landed_at is not None:
                # GPS positions jitter and wander; the marker as the camera last saw it from the
                # vehicle does not: the miss is that offset when there is one.
                gps_error = distance_m(landed_at, estimate)
                body["target_error_m"] = round(
                    gps_error if self.touchdown_offset_m is None else self.touchdown_offset_m, 3
                )
                body["gps_target_error_m"] = round(gps_error, 3)
        return body

    def _paper_rmse(self) -> float | None:
        """The paper's figure: estimates during the descent against the mean of those below 0.5 m."""
        low = [e for h, e in self._estimates if h <= REFERENCE_HEIGHT_M]
        if not low:
            return None
        ref = np.mean(low, axis=0)
        errors = np.array([e - ref for _, e in self._estimates])
        return round(float(np.sqrt(np.mean(np.sum(errors**2, axis=1)))), 4)


class VisionLanding:
    """What lasts across landings: the camera, the calibration and the landing configuration."""

    def __init__(
        self,
        camera: Camera,
        calibration: CameraCalibration,
        config: LandingConfig,
        *,
        home_landing: bool = True,
        camera_latency_s: float = 0.0,
        note: str | None = None,
    ) -> None:
        self.camera = camera
        self.calibration = calibration
        self.config = config
        self.home_landing = home_landing
        self.camera_latency_s = camera_latency_s
        #: Why the vision landing runs degraded (e.g. the fallback detector), reported at start.
        self.note = note

    def begin(
        self,
        reference: GeoPoint,
        state: Callable[[], VehicleState],
        clock: Callable[[], float],
        not_found: NotFoundPolicy | None = None,
    ) -> LandingRun:
        """A new attempt over ``reference`` (the lander's NED origin and first guess)."""
        config = self.config
        if not_found is not None and not_found is not config.not_found_policy:
            config = config.model_copy(update={"not_found_policy": not_found})
        lander = PrecisionLander(config, self.calibration, np.zeros(3), reference=reference)
        return LandingRun(self.camera, lander, reference, state, clock, self.camera_latency_s)

    async def picture(self, caption: str | None = None) -> Picture | None:
        return await self.camera.picture(caption)

    async def close(self) -> None:
        await self.camera.close()
