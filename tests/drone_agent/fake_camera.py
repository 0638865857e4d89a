"""A camera for the agent's unit tests: real implementations of the source and detector plugs.

``BlankSource`` publishes grey frames at a steady rate (what a camera does;
the picture itself is not the subject here). ``MarkerProjector`` is a
detector that "sees" a marker by projecting its surveyed point through the
real fisheye model from the vehicle's true pose, giving the pixel a perfect
detector would: the agent's geolocation, lander and phases then run exactly
as in flight, at no rendering cost. The renderer and the real detectors are
the subject of drone_agent/vision's tests and of tests/integration.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable

import numpy as np

from drone_agent.vision.detectors import Detection, Detector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.sources import FrameSource, SourceError
from skydrop_contracts.geo import GeoPoint, LocalProjection

#: The vehicle's true position and R_ned_body now.
TruePose = Callable[[], tuple[GeoPoint, np.ndarray] | None]


class BlankSource(FrameSource):
    def __init__(self, fps: float = 60.0, fail_after: int | None = None) -> None:
        super().__init__("blank")
        self.period_s = 1.0 / fps
        self.fail_after = fail_after
        self.opened = 0

    async def _run(self) -> None:
        self.opened += 1
        image = np.full((720, 900, 3), 128, np.uint8)
        while True:
            if self.fail_after is not None and self._seq >= self.fail_after:
                raise SourceError("camera unplugged")
            self._publish(image)
            await asyncio.sleep(self.period_s)


class MarkerProjector(Detector):
    name = "projector"

    def __init__(
        self, calibration: CameraCalibration, markers: list[GeoPoint], pose: TruePose
    ) -> None:
        self.calibration = calibration
        self.markers = markers
        self.pose = pose
        self.frames = 0

    def detect(self, image_bgr: np.ndarray) -> list[Detection]:
        self.frames += 1
        pose = self.pose()
        if pose is None:
            return []
        found = [d for m in self.markers if (d := self._project(m, *pose)) is not None]
        return found

    def _project(self, marker: GeoPoint, vehicle: GeoPoint, R_nb: np.ndarray) -> Detection | None:  # noqa: N803
        ned = LocalProjection.at(marker).to_ned(vehicle)  # the vehicle about the marker
        mount = self.calibration.mount
        lens = np.array([ned.north_m, ned.east_m, ned.down_m]) + R_nb @ np.array(
            mount.position_body_m
        )
        ray = (R_nb @ mount.R_body_cam).T @ (-lens)  # lens → marker (the origin), camera frame
        if ray[2] <= 0:
            return None
        model = self.calibration.model
        col, row = model.ray_to_pixel(ray[None, :])[0]
        if not (np.isfinite(col) and 0 <= col < model.width and 0 <= row < model.height):
            return None
        half = 20.0
        return Detection((col - half, row - half, col + half, row + half), (col, row), 0.99)
