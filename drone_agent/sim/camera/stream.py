"""The camera as an IP camera: an MJPEG HTTP stream and a single-frame endpoint.

``GET /stream.mjpg`` is ``multipart/x-mixed-replace`` JPEG frames at ``fps``
(what ``cv2.VideoCapture("http://host:port/stream.mjpg")`` and browsers open);
``GET /frame.jpg`` is one JPEG. Every streamed frame carries ``X-Timestamp``
(wall-clock seconds when its pose was taken, as mjpg-streamer's), so a client
pairs it with the vehicle's state at exposure however long rendering and
encoding took. Anything else is 404, a method other than GET/HEAD is 405, a
garbled request is 400.

Usage (the simulator's composition root)::

    server = MjpegServer(lambda: renderer.render(pose.position, pose.R, clock.t), port=port)
    await server.start()          # server.port is the bound port (port=0 picks one)
    ...
    await server.close()

The frame provider is called once per tick while anyone watches (never more
often, however many clients), in a worker thread when ``provider_in_thread``
(rendering and JPEG encoding release the GIL; the event loop keeps serving
MAVLink), so it must only read the state it renders from.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import time
from collections.abc import Callable

import cv2
import numpy as np
import structlog

FrameProvider = Callable[[], np.ndarray | None]
BOUNDARY = "skydropframe"
_MAX_REQUEST_BYTES = 8192

log = structlog.get_logger(__name__)


class MjpegServer:
    def __init__(
        self,
        provider: FrameProvider,
        *,
        host: str = "127.0.0.1",
        port: int = 0,
        fps: float = 30.0,
        jpeg_quality: int = 85,
        provider_in_thread: bool = True,
    ) -> None:
        if not 0.1 <= fps <= 120:
            raise ValueError("fps must be within 0.1..120")
        if not 5 <= jpeg_quality <= 100:
            raise ValueError("jpeg_quality must be within 5..100")
        self._provider = provider
        self._host, self._requested_port = host, port
        self._period_s = 1.0 / fps
        self._quality = jpeg_quality
        self._in_thread = provider_in_thread
        self._server: asyncio.Server | None = None
        self._frame: bytes | None = None
        self._frame_seq = 0
        self._frame_time = 0.0
        self._frame_taken = 0.0  # time.time() when the provider was asked for it
        self._new_frame = asyncio.Condition()
        self._producer: asyncio.Task[None] | None = None
        self._watchers = 0
        self._clients: set[asyncio.Task[None]] = set()

    @property
    def port(self) -> int:
        if self._server is None:
            raise RuntimeError("server not started")
        return int(self._server.sockets[0].getsockname()[1])

    @property
    def url(self) -> str:
        return f"http://{self._host}:{self.port}/stream.mjpg"

    async def start(self) -> None:
        self._server = await asyncio.start_server(self._handle, self._host, self._requested_port)
        log.info("camera_stream_started", host=self._host, port=self.port)

    async def close(self) -> None:
        if self._server is not None:
            self._server.close()
        for task in list(self._clients):
            task.cancel()
        if self._producer is not None:
            self._producer.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._producer
        for task in list(self._clients):
            with contextlib.suppress(asyncio.CancelledError, ConnectionError):
                await task
        if self._server is not None:
            await self._server.wait_closed()
            self._server = None

    async def __aenter__(self) -> MjpegServer:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    # ----------------------------------------------------------------- frames

    def _encode(self) -> bytes | None:
        image = self._provider()
        if image is None:
            return None
        ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self._quality])
        return buf.tobytes() if ok else None

    async def _grab(self) -> bytes | None:
        taken = time.time()
        jpeg = await asyncio.to_thread(self._encode) if self._in_thread else self._encode()
        if jpeg is not None:
            async with self._new_frame:
                self._frame, self._frame_seq, self._frame_time, self._frame_taken = (
                    jpeg,
                    self._frame_seq + 1,
                    time.monotonic(),
                    taken,
                )
                self._new_frame.notify_all()
        return jpeg

    async def _produce(self) -> None:
        next_t = time.monotonic()
        while self._watchers > 0:
            try:
                await self._grab()
            except Exception:  # a bad frame must not kill the stream
                log.exception("camera_frame_failed")
            next_t = max(next_t + self._period_s, time.monotonic())
            await asyncio.sleep(max(0.0, next_t - time.monotonic()))
        self._producer = None

    async def _single_frame(self) -> bytes | None:
        if self._frame is not None and time.monotonic() - self._frame_time < self._period_s:
            return self._frame
        return await self._grab()

    # ----------------------------------------------------------------- HTTP

    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        task = asyncio.current_task()
        assert task is not None
        self._clients.add(task)
        try:
            await self._serve(reader, writer)
        except (
            ConnectionError,
            asyncio.IncompleteReadError,
            asyncio.LimitOverrunError,
            TimeoutError,
        ):
            pass
        finally:
            self._clients.discard(task)
            writer.close()
            with contextlib.suppress(Exception):
                await writer.wait_closed()

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        async with asyncio.timeout(10.0):
            head = await reader.readuntil(b"\r\n\r\n")
        if len(head) > _MAX_REQUEST_BYTES:
            await _respond(writer, 431, b"request header too large\n")
            return
        try:
            method, target, _version = head.split(b"\r\n", 1)[0].decode("latin-1").split(" ")
        except ValueError:
            await _respond(writer, 400, b"bad request line\n")
            return
        path = target.split("?", 1)[0]
        if path not in ("/stream.mjpg", "/frame.jpg"):
            await _respond(writer, 404, b"not found: try /stream.mjpg or /frame.jpg\n")
            return
        if method not in ("GET", "HEAD"):
            await _respond(writer, 405, b"method not allowed\n", extra=b"Allow: GET, HEAD\r\n")
            return
        if path == "/frame.jpg":
            jpeg = await self._single_frame()
            if jpeg is None:
                await _respond(writer, 503, b"no frame yet\n")
                return
            await _respond(writer, 200, jpeg, content_type=b"image/jpeg", body=method == "GET")
            return
        writer.write(
            b"HTTP/1.1 200 OK\r\nCache-Control: no-cache, no-store\r\nConnection: close\r\n"
            b"Content-Type: multipart/x-mixed-replace;boundary=" + BOUNDARY.encode() + b"\r\n\r\n"
        )
        await writer.drain()
        if method == "HEAD":
            return
        await self._stream(writer)

    def _newer_than(self, seq: int) -> bool:
        return self._frame_seq != seq

    async def _stream(self, writer: asyncio.StreamWriter) -> None:
        self._watchers += 1
        if self._producer is None:
            self._producer = asyncio.create_task(self._produce())
        try:
            seen = self._frame_seq
            while True:
                async with self._new_frame:
                    await self._new_frame.wait_for(functools.partial(self._newer_than, seen))
                    jpeg, seen, taken = self._frame, self._frame_seq, self._frame_taken
                assert jpeg is not None
                writer.write(
                    b"--" + BOUNDARY.encode() + b"\r\nContent-Type: image/jpeg\r\n"
                    b"Content-Length: " + str(len(jpeg)).encode() + b"\r\n"
                    b"X-Timestamp: " + f"{taken:.6f}".encode() + b"\r\n\r\n" + jpeg + b"\r\n"
                )
                await writer.drain()
        finally:
            self._watchers -= 1


async def _respond(
    writer: asyncio.StreamWriter,
    status: int,
    payload: bytes,
    *,
    content_type: bytes = b"text/plain; charset=utf-8",
    extra: bytes = b"",
    body: bool = True,
) -> None:
    reason = {
        200: b"OK",
        400: b"Bad Request",
        404: b"Not Found",
        405: b"Method Not Allowed",
        431: b"Request Header Fields Too Large",
        503: b"Service Unavailable",
    }[status]
    writer.write(
        b"HTTP/1.1 "
        + str(status).encode()
        + b" "
        + reason
        + b"\r\nContent-Type: "
        + content_type
        + b"\r\nContent-Length: "
        + str(len(payload)).encode()
        + b"\r\nConnection: close\r\n"
        + extra
        + b"\r\n"
        + (payload if body else b"")
    )
    await writer.drain()
