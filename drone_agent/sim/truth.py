"""Ground truth for evaluation, kept off MAVLink: an HTTP JSON endpoint and an optional log.

``GET /truth`` returns ``SimVehicle.truth()`` (true pose, attitude, wind, GPS
error, payload, the markers' true positions, every touchdown and parcel
release so far); ``GET /health`` returns ``{"ok": true}``. Anything else is 404,
a method other than GET is 405. The log, when asked for, is JSON lines of the
same document at ``period_s`` of simulated time, each stamped with the wall clock
(``wall_time_s``, Unix time): several simulators' logs share no simulated clock, and
comparing their vehicles (the separation of a fleet) needs one.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import structlog

log = structlog.get_logger(__name__)
_MAX_REQUEST_BYTES = 8192


class TruthServer:
    def __init__(
        self, snapshot: Callable[[], dict[str, Any]], host: str = "127.0.0.1", port: int = 0
    ) -> None:
        self._snapshot = snapshot
        self._host, self._port = host, port
        self._server: asyncio.Server | None = None

    @property
    def port(self) -> int:
        assert self._server is not None
        return int(self._server.sockets[0].getsockname()[1])

    async def start(self) -> None:
        self._server = await asyncio.start_server(self._handle, self._host, self._port)

    async def close(self) -> None:
        if self._server is not None:
            self._server.close()
            await self._server.wait_closed()
            self._server = None

    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        try:
            async with asyncio.timeout(5.0):
                head = await reader.readuntil(b"\r\n\r\n")
            status, body = self._respond(head[:_MAX_REQUEST_BYTES])
        except (
            asyncio.IncompleteReadError,
            asyncio.LimitOverrunError,
            TimeoutError,
            ConnectionError,
        ):
            status, body = "400 Bad Request", {"error": "bad request"}
        payload = json.dumps(body).encode()
        with contextlib.suppress(ConnectionError):
            writer.write(
                f"HTTP/1.1 {status}\r\nContent-Type: application/json\r\nContent-Length: {len(payload)}\r\n"
                "Connection: close\r\nCache-Control: no-store\r\n\r\n".encode()
                + payload
            )
            await writer.drain()
        writer.close()

    def _respond(self, head: bytes) -> tuple[str, dict[str, Any]]:
        parts = head.split(b"\r\n", 1)[0].split(b" ")
        if len(parts) != 3:
            return "400 Bad Request", {"error": "bad request line"}
        method, path = parts[0], parts[1].split(b"?", 1)[0]
        if method != b"GET":
            return "405 Method Not Allowed", {"error": "only GET"}
        if path == b"/truth":
            return "200 OK", self._snapshot()
        if path == b"/health":
            return "200 OK", {"ok": True}
        return "404 Not Found", {"error": "not found", "paths": ["/truth", "/health"]}


class TruthLog:
    """JSON lines of the truth every ``period_s`` of simulated time."""

    def __init__(self, path: Path, period_s: float = 0.1) -> None:
        self.path = path
        self.period_s = period_s
        self._file: IO[str] | None = path.open("a", encoding="utf-8")
        self._next_s = 0.0

    def maybe_write(self, time_s: float, snapshot: Callable[[], dict[str, Any]]) -> None:
        if self._file is None or time_s < self._next_s:
            return
        self._next_s = time_s + self.period_s
        self._file.write(json.dumps({**snapshot(), "wall_time_s": time.time()}) + "\n")

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
