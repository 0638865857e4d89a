"""Frame → detection → landing step, and the operator's annotated snapshots.

The glue the agent's landing phases and the landing bench share::

    async with open_source(settings.camera_source) as source:
        vision = VisionPipeline(source, make_detector("ssd"), calibration, config)
        lander = vision.lander(target_guess_ned_m=np.zeros(3), reference=dp_n)
        while True:                                   # at config.setpoint_rate_hz
            step = await vision.step(lander, sample)  # newest frame, detected off the event loop
            ...
        jpeg, w, h = await vision.snapshot_jpeg()     # at most every snapshot_interval_s

Detection runs in a worker thread (onnxruntime and OpenCV release the GIL),
so the event loop keeps streaming setpoints. A frame is detected once; a
control step with no new frame reuses no detection (Algorithm 1 then keeps
the last estimate).
"""

from __future__ import annotations

import asyncio
import time

import cv2
import numpy as np

from drone_agent.vision.config import LandingConfig
from drone_agent.vision.detectors.base import Detection, Detector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.landing import LandingStep, PrecisionLander, VehicleSample
from drone_agent.vision.sources.base import Frame, FrameSource
from skydrop_contracts.geo import GeoPoint


def annotate(
    image: np.ndarray, detections: list[Detection], caption: str | None = None
) -> np.ndarray:
    """A copy of the frame with the pads' boxes, centres and scores drawn (and a caption)."""
    out = image.copy()
    for i, d in enumerate(detections):
        color = (0, 220, 0) if i == 0 else (0, 200, 255)
        x0, y0, x1, y1 = (int(round(v)) for v in d.box_px)
        cv2.rectangle(out, (x0, y0), (x1, y1), color, 2)
        cx, cy = (int(round(v)) for v in d.center_px)
        cv2.drawMarker(out, (cx, cy), color, cv2.MARKER_CROSS, 18, 2)
        cv2.putText(
            out,
            f"H {d.score:.2f}",
            (x0, max(14, y0 - 6)),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.55,
            color,
            2,
            cv2.LINE_AA,
        )
    if caption:
        cv2.putText(
            out,
            caption,
            (10, out.shape[0] - 12),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.6,
            (255, 255, 255),
            2,
            cv2.LINE_AA,
        )
    return out


def snapshot(
    image: np.ndarray,
    detections: list[Detection],
    caption: str | None = None,
    max_width: int = 640,
    quality: int = 70,
) -> tuple[bytes, int, int]:
    """A small JPEG of the annotated frame for the operator's UI: (bytes, width, height)."""
    out = annotate(image, detections, caption)
    if out.shape[1] > max_width:
        scale = max_width / out.shape[1]
        out = cv2.resize(
            out, (max_width, int(round(out.shape[0] * scale))), interpolation=cv2.INTER_AREA
        )
    ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return buf.tobytes(), out.shape[1], out.shape[0]


class VisionPipeline:
    def __init__(
        self,
        source: FrameSource,
        detector: Detector,
        calibration: CameraCalibration,
        config: LandingConfig,
    ) -> None:
        self.source = source
        self.detector = detector
        self.calibration = calibration
        self.config = config
        self._frame: Frame | None = None
        self._detections: list[Detection] = []
        self._snapshot: tuple[bytes, int, int] | None = None
        self._snapshot_t = -float("inf")

    def lander(
        self, target_guess_ned_m: np.ndarray, reference: GeoPoint | None = None
    ) -> PrecisionLander:
        return PrecisionLander(self.config, self.calibration, target_guess_ned_m, reference)

    async def look(self, timeout_s: float = 0.0) -> list[Detection] | None:
        """Detections in the newest frame not yet looked at; None when no new frame came."""
        await self.source.start()
        frame = await self.source.read(timeout_s) if timeout_s > 0 else self._newest()
        if frame is None:
            return None
        self._frame = frame
        self._detections = await asyncio.to_thread(self.detector.detect, frame.image)
        return self._detections

    def _newest(self) -> Frame | None:
        frame = self.source.latest
        if frame is None or (self._frame is not None and frame.seq <= self._frame.seq):
            return None
        return frame

    async def step(self, lander: PrecisionLander, sample: VehicleSample) -> LandingStep:
        """One control step on the newest frame (no new frame: no detection this step)."""
        detections = await self.look()
        return lander.update(sample, detections or [])

    async def snapshot_jpeg(self, caption: str | None = None) -> tuple[bytes, int, int] | None:
        """The latest frame with its detections drawn, at most every ``snapshot_interval_s``."""
        now = time.monotonic()
        if self._snapshot is not None and now - self._snapshot_t < self.config.snapshot_interval_s:
            return self._snapshot
        frame = self._frame or self.source.latest
        if frame is None:
            return None
        detections = self._detections if frame is self._frame else []
        self._snapshot = await asyncio.to_thread(snapshot, frame.image, detections, caption)
        self._snapshot_t = now
        return self._snapshot
