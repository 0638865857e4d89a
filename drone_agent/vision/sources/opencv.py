"""RTSP streams and video files through OpenCV (FFmpeg), read in a worker thread.

Files are paced at their own frame rate (a recorded flight replays in real
time) and end the stream at their last frame; RTSP is read as fast as it comes.
"""

from __future__ import annotations

import asyncio
import time

import cv2

from drone_agent.vision.sources.base import FrameSource, SourceError


class OpenCvSource(FrameSource):
    def __init__(self, target: str, api: int = cv2.CAP_ANY, pace: bool | None = None) -> None:
        super().__init__(target)
        self.target = target
        self.api = api
        self.pace = (
            pace if pace is not None else not target.lower().startswith(("rtsp://", "rtsps://"))
        )

    def _open(self) -> cv2.VideoCapture:
        cap = cv2.VideoCapture(self.target, self.api)
        if not cap.isOpened():
            raise SourceError(f"cannot open {self.target}")
        return cap

    async def _run(self) -> None:
        cap = await asyncio.to_thread(self._open)
        try:
            fps = cap.get(cv2.CAP_PROP_FPS) or 30.0
            period = 1.0 / fps if self.pace and 1.0 <= fps <= 240.0 else 0.0
            next_t = time.monotonic()
            while True:
                ok, image = await asyncio.to_thread(cap.read)
                if not ok:
                    if self.pace:  # a file ended: keep the last frame as the latest
                        return
                    raise SourceError(f"{self.target}: stream ended")
                self._publish(image)
                if period:
                    next_t = max(next_t + period, time.monotonic() - period)
                    await asyncio.sleep(max(0.0, next_t - time.monotonic()))
        finally:
            cap.release()
