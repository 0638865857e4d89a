"""MJPEG over HTTP (IP cameras, the simulator's ``/stream.mjpg``), read asynchronously with httpx.

JPEGs are cut from the byte stream by their start/end markers, so any
``multipart/x-mixed-replace`` boundary works. A part header ``X-Timestamp``
(mjpg-streamer's: wall-clock seconds when the frame was taken, the simulator's
too) stamps the frame with its exposure time only when the part comes in one read; a larger
part's header goes with the bytes before its JPEG, and the frame counts from its arrival
(docs/vision.md, "Pose of the exposure").
A dropped connection is retried with a growing pause; an HTTP error status is a
clear error.
"""

from __future__ import annotations

import asyncio
import re
import time

import cv2
import httpx
import numpy as np
import structlog

from drone_agent.vision.sources.base import FrameSource, SourceError

log = structlog.get_logger(__name__)
_SOI, _EOI = b"\xff\xd8", b"\xff\xd9"
_MAX_BUFFER = 8 * 1024 * 1024
_TIMESTAMP = re.compile(rb"X-Timestamp:\s*([0-9]+(?:\.[0-9]+)?)", re.IGNORECASE)


def exposure_monotonic(part_header: bytes) -> float | None:
    """The part's ``X-Timestamp`` (wall clock) on the monotonic clock; None without one."""
    match = _TIMESTAMP.search(part_header)
    if match is None:
        return None
    return float(match.group(1)) - time.time() + time.monotonic()


class MjpegSource(FrameSource):
    def __init__(self, url: str, retry_s: float = 0.5, max_retry_s: float = 5.0) -> None:
        super().__init__(url)
        self.url = url
        self.retry_s = retry_s
        self.max_retry_s = max_retry_s

    async def _run(self) -> None:
        pause = self.retry_s
        async with httpx.AsyncClient(timeout=httpx.Timeout(5.0, read=10.0)) as client:
            while True:
                try:
                    async with client.stream("GET", self.url) as resp:
                        if resp.status_code != 200:
                            raise SourceError(f"HTTP {resp.status_code} from {self.url}")
                        pause = self.retry_s
                        await self._consume(resp)
                except (httpx.TransportError, httpx.StreamError) as exc:
                    log.warning("camera_stream_retry", url=self.url, error=str(exc), pause_s=pause)
                await asyncio.sleep(pause)
                pause = min(self.max_retry_s, pause * 2)

    async def _consume(self, resp: httpx.Response) -> None:
        buf = bytearray()
        async for chunk in resp.aiter_bytes():
            buf += chunk
            while True:
                start = buf.find(_SOI)
                if start < 0:
                    buf.clear()
                    break
                end = buf.find(_EOI, start + 2)
                if end < 0:
                    del buf[:start]
                    break
                taken = exposure_monotonic(bytes(buf[:start]))
                image = cv2.imdecode(
                    np.frombuffer(bytes(buf[start : end + 2]), np.uint8), cv2.IMREAD_COLOR
                )
                del buf[: end + 2]
                if image is not None:
                    self._publish(image, taken)
            if len(buf) > _MAX_BUFFER:  # no JPEG end in 8 MB: not an MJPEG stream
                raise SourceError(f"{self.url} does not look like an MJPEG stream")
