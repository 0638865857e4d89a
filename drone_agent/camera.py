"""The agent's camera: the frame source opened on demand, the detector, and annotated snapshots.

The source is opened when something needs frames (a landing attempt, a
snapshot) and closed again after ``camera_idle_s`` unused: the simulator
renders, and the agent decodes, only while someone watches. Sources keep only
the newest frame, so a slow detector drops stale frames instead of queueing
them. Detection runs in a worker thread (onnxruntime and OpenCV release the
GIL), never on the event loop that streams setpoints and serves the link.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, field

import structlog

from drone_agent.vision.detectors import Detection, Detector
from drone_agent.vision.pipeline import snapshot
from drone_agent.vision.sources import Frame, FrameSource, SourceError

log = structlog.get_logger(__name__)
CLOSE_TIMEOUT_S = 2.0


@dataclass(frozen=True, slots=True)
class Look:
    """One detected frame."""

    frame: Frame
    detections: list[Detection]
    #: Unconfirmed boxes when there is no detection (``Sighting``): the lander's, never drawn.
    candidates: list[Detection] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class Picture:
    """A JPEG of the camera with the detection drawn, for the operator."""

    jpeg: bytes
    width: int
    height: int
    detection_box_px: tuple[float, float, float, float] | None
    detection_score: float | None


class Camera:
    def __init__(
        self,
        open_source: Callable[[], FrameSource],
        detector: Detector,
        *,
        idle_close_s: float = 10.0,
        snapshot_timeout_s: float = 3.0,
    ) -> None:
        self._open_source = open_source
        self.detector = detector
        self._idle_close_s = idle_close_s
        self._snapshot_timeout_s = snapshot_timeout_s
        self._source: FrameSource | None = None
        self._users = 0
        self._last_used = time.monotonic()
        self._reaper: asyncio.Task[None] | None = None
        self._last_look: Look | None = None

    # ----------------------------------------------------------------- source lifetime

    async def _ensure(self) -> FrameSource:
        self._last_used = time.monotonic()
        if self._source is None:
            self._source = self._open_source()
            await self._source.start()
            log.info("camera opened", source=self._source.name)
        if self._reaper is None:
            self._reaper = asyncio.create_task(self._reap(), name="camera-idle")
        return self._source

    async def _reap(self) -> None:
        while self._source is not None:
            await asyncio.sleep(min(1.0, self._idle_close_s / 2))
            if self._users == 0 and time.monotonic() - self._last_used > self._idle_close_s:
                await self._close_source()
        self._reaper = None

    async def _close_source(self) -> None:
        source, self._source = self._source, None
        if source is not None:
            closing = asyncio.create_task(source.close())
            await asyncio.wait({closing}, timeout=CLOSE_TIMEOUT_S)  # never hang on a camera
            log.info("camera closed", source=source.name, clean=closing.done())

    @contextlib.asynccontextmanager
    async def watching(self) -> AsyncIterator[FrameSource]:
        """Keep the source open while inside (a landing attempt)."""
        self._users += 1
        try:
            yield await self._ensure()
        finally:
            self._users -= 1
            self._last_used = time.monotonic()

    async def close(self) -> None:
        if self._reaper is not None:
            self._reaper.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._reaper
            self._reaper = None
        await self._close_source()

    # ----------------------------------------------------------------- detection

    async def detect(self, frame: Frame) -> Look:
        sighting = await asyncio.to_thread(self.detector.sight, frame.image)
        look = Look(frame, sighting.detections, sighting.candidates)
        self._last_look = look
        self._last_used = time.monotonic()
        return look

    # ----------------------------------------------------------------- snapshots

    async def picture(self, caption: str | None = None) -> Picture | None:
        """The newest frame with its detection drawn; None when the camera gives no frame."""
        look = self._last_look
        fresh = look is not None and time.monotonic() - look.frame.t_s < 1.0
        if not fresh:
            try:
                async with self.watching() as source:
                    frame = await source.read(self._snapshot_timeout_s)
                    if frame is None:
                        log.warning("no camera frame for a snapshot")
                        return None
                    look = await self.detect(frame)
            except SourceError as exc:
                log.warning("camera failed for a snapshot", error=str(exc))
                return None
        assert look is not None
        jpeg, width, height = await asyncio.to_thread(
            snapshot, look.frame.image, look.detections, caption
        )
        best = look.detections[0] if look.detections else None
        scale = width / look.frame.image.shape[1]
        return Picture(
            jpeg=jpeg,
            width=width,
            height=height,
            detection_box_px=tuple(float(v) * scale for v in best.box_px) if best else None,
            detection_score=float(best.score) if best else None,
        )
