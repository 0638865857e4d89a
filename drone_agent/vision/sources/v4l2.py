"""A V4L2 camera (``/dev/videoN`` or an index), asking for the paper's 900 × 720 at 30 Hz.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import cv2

from drone_agent.vision.sources.base import SourceError
from drone_agent.vision.sources.opencv import OpenCvSource


class V4l2Source(OpenCvSource):
    def __init__(self, device: str, width: int = 900, height: int = 720, fps: float = 30.0) -> None:
        super().__init__(device, api=cv2.CAP_V4L2, pace=False)
        self.size = (width, height)
        self.fps = fps

    def _open(self) -> cv2.VideoCapture:
        target: int | str = int(self.target) if self.target.isdigit() else self.target
        cap = cv2.VideoCapture(target, cv2.CAP_V4L2)
        if not cap.isOpened():
            raise SourceError(f"cannot open V4L2 device {self.target}")
        cap.set(cv2.CAP_PROP_FRAME_WIDTH, self.size[0])
        cap.set(cv2.CAP_PROP_FRAME_HEIGHT, self.size[1])
        cap.set(cv2.CAP_PROP_FPS, self.fps)
        return cap
