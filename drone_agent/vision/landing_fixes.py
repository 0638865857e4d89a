"""Where this step's detections and candidates put the marker, and from how high.

The lander's geometry per frame: the lens height above the pad (the range finder
where it agrees with the altitude), the GeoLocation of the best usable detection
with the gate against far-off jumps, and whether an unconfirmed candidate lies near
the estimate. Frames and units as in :mod:`drone_agent.vision.landing`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from drone_agent.vision.config import LandingConfig
from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.geolocate import (
    GeolocationError,
    lens_height_from_range,
    lens_position_ned,
    relative_position,
)

if TYPE_CHECKING:
    from drone_agent.vision.landing import VehicleSample


class MarkerFixes:
    #: Consecutive far-off fixes after which they are believed (the first lock was a false one).
    JUMPS_TO_ACCEPT = 10

    def __init__(self, config: LandingConfig, calibration: CameraCalibration) -> None:
        self.config = config
        self.calibration = calibration
        self._jumps = 0  # far-off fixes in a row

    def height(self, s: VehicleSample, target_down: float) -> float:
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

    def fix(
        self,
        s: VehicleSample,
        detections: list[Detection],
        height: float,
        estimate: np.ndarray | None,
        tracking: bool,
    ) -> np.ndarray | None:
        """GeoLocation of the best usable detection (nearest the estimate when tracking)."""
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
        if estimate is not None and best[0] > self.config.max_jump_m + 0.1 * height and tracking:
            self._jumps += 1  # far from the estimate: a false detection, unless it keeps coming
            if self._jumps < self.JUMPS_TO_ACCEPT:
                return None
        self._jumps = 0
        return best[1]

    def candidate_near(
        self,
        s: VehicleSample,
        candidates: Sequence[Detection],
        height: float,
        estimate: np.ndarray | None,
    ) -> bool:
        """Whether a candidate geolocates within ``candidate_gate_m`` (+5 % of the height) of L."""
        c = self.config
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
