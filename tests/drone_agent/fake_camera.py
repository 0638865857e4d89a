"""A camera for the agent's unit tests: real implementations of the source and detector plugs.

``BlankSource`` publishes grey frames at a steady rate (what a camera does;
the picture itself is not the subject here), each stamped with its exposure
time and, in its first pixels, its sequence number, and it remembers the
vehicle's true pose at each exposure. ``MarkerProjector`` is a detector that
"sees" a marker by projecting its surveyed point through the real fisheye
model from the pose the frame was taken in, giving the pixel a perfect
detector would: the agent's geolocation, lander and phases then run exactly
as in flight, at no rendering cost, and however late the detector runs (a
slow machine, a sped-up clock) the picture matches its exposure, as a real
camera's does. The renderer and the real detectors are the subject of
drone_agent/vision's tests and of tests/integration.
"""

from __future__ import annotations

import asyncio
import time
from collections import OrderedDict
from collections.abc import Callable

import numpy as np

from drone_agent.vision.detectors import Detection, Detector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.sources import FrameSource, SourceError
from skydrop_contracts.geo import GeoPoint, LocalProjection

#: The vehicle's true position and R_ned_body.
Pose = tuple[GeoPoint, np.ndarray]
#: The true pose now (None before the vehicle has one).
TruePose = Callable[[], Pose | None]
#: The true pose a picture was taken in.
PoseOfPicture = Callable[[np.ndarray], Pose | None]
#: Exposures remembered (2 s at 60 Hz: far more than a detector lags).
KEPT_EXPOSURES = 120


class BlankSource(FrameSource):
    def __init__(
        self, fps: float = 60.0, fail_after: int | None = None, pose: TruePose | None = None
    ) -> None:
        super().__init__("blank")
        self.period_s = 1.0 / fps
        self.fail_after = fail_after
        self.pose = pose
        self.opened = 0
        self._exposures: OrderedDict[int, Pose | None] = OrderedDict()

    async def _run(self) -> None:
        self.opened += 1
        grey = np.full((720, 900, 3), 128, np.uint8)
        while True:
            if self.fail_after is not None and self._seq >= self.fail_after:
                raise SourceError("camera unplugged")
            seq = self._seq + 1
            image = grey.copy()
            image[0, :8, 0] = np.frombuffer(seq.to_bytes(8, "little"), np.uint8)
            self._exposures[seq] = self.pose() if self.pose is not None else None
            while len(self._exposures) > KEPT_EXPOSURES:
                self._exposures.popitem(last=False)
            self._publish(image, t_s=time.monotonic())
            await asyncio.sleep(self.period_s)

    def pose_of(self, image: np.ndarray) -> Pose | None:
        """The true pose the frame was taken in (None for a picture this source did not take)."""
        seq = int.from_bytes(image[0, :8, 0].tobytes(), "little")
        return self._exposures.get(seq)


class MarkerProjector(Detector):
    name = "projector"

    def __init__(
        self, calibration: CameraCalibration, markers: list[GeoPoint], pose_of: PoseOfPicture
    ) -> None:
        self.calibration = calibration
        self.markers = markers
        self.pose_of = pose_of
        self.frames = 0

    def detect(self, image_bgr: np.ndarray) -> list[Detection]:
        self.frames += 1
        pose = self.pose_of(image_bgr)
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
