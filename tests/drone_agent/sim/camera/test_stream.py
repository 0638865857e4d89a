"""The MJPEG server over a real socket: OpenCV opens it like an IP camera."""

from __future__ import annotations

import asyncio
import threading

import cv2
import httpx
import numpy as np
import pytest

from drone_agent.sim.camera.stream import MjpegServer


class CountingProvider:
    """Frames whose brightness encodes how many were made."""

    def __init__(self, fail_every: int = 0) -> None:
        self.calls = 0
        self.fail_every = fail_every
        self._lock = threading.Lock()

    def __call__(self) -> np.ndarray:
        with self._lock:
            self.calls += 1
            n = self.calls
        if self.fail_every and n % self.fail_every == 0:
            raise RuntimeError("renderer hiccup")
        img = np.zeros((720, 900, 3), np.uint8)
        img[:, :450] = (40 + 10 * n) % 256
        return img


async def test_opencv_reads_the_mjpeg_stream() -> None:
    provider = CountingProvider()
    async with MjpegServer(provider, fps=30) as server:

        def read_frames() -> list[np.ndarray]:
            cap = cv2.VideoCapture(server.url)
            assert cap.isOpened()
            frames = []
            for _ in range(5):
                ok, frame = cap.read()
                assert ok
                frames.append(frame)
            cap.release()
            return frames

        frames = await asyncio.to_thread(read_frames)
    assert all(f.shape == (720, 900, 3) for f in frames)
    lefts = [int(f[:, :450].mean()) for f in frames]
    assert len(set(lefts)) == 5  # five distinct frames, not one repeated
    assert all(f[:, 460:].mean() < 5 for f in frames)


async def test_single_frame_endpoint_and_errors() -> None:
    async with MjpegServer(CountingProvider(), fps=10) as server:
        base = f"http://127.0.0.1:{server.port}"
        async with httpx.AsyncClient() as client:
            r = await client.get(base + "/frame.jpg")
            assert r.status_code == 200 and r.headers["content-type"] == "image/jpeg"
            img = cv2.imdecode(np.frombuffer(r.content, np.uint8), cv2.IMREAD_COLOR)
            assert img is not None and img.shape == (720, 900, 3)
            assert (await client.get(base + "/other")).status_code == 404
            r = await client.post(base + "/frame.jpg")
            assert r.status_code == 405 and "GET" in r.headers["allow"]
            head = await client.head(base + "/stream.mjpg")
            assert head.headers["content-type"].startswith("multipart/x-mixed-replace")
        reader, writer = await asyncio.open_connection("127.0.0.1", server.port)
        writer.write(b"garbage\r\n\r\n")
        assert (await reader.read()).startswith(b"HTTP/1.1 400")
        writer.close()


async def test_many_watchers_share_one_render_per_tick_and_survive_errors() -> None:
    provider = CountingProvider(fail_every=4)
    async with MjpegServer(provider, fps=20) as server:

        async def watch() -> int:
            parts = 0
            async with httpx.AsyncClient(timeout=5) as client:
                async with client.stream("GET", server.url) as r:
                    async for chunk in r.aiter_bytes():
                        parts += chunk.count(b"Content-Type: image/jpeg")
                        if parts >= 6:
                            return parts
            return parts

        counts = await asyncio.gather(*(watch() for _ in range(3)))
    assert all(c >= 6 for c in counts)
    # Three watchers, one provider call per tick: far fewer calls than frames served.
    assert provider.calls < 6 * 3


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError):
        MjpegServer(CountingProvider(), fps=0)
    with pytest.raises(ValueError):
        MjpegServer(CountingProvider(), jpeg_quality=101)
