"""The camera-source plug: one small interface, one file per kind, chosen by URI.

A source keeps only the *latest* frame (a landing wants the newest view, not
a backlog): a background task reads the camera and replaces it. ``read()``
waits for a frame newer than the last one it returned; ``latest`` is the
newest without waiting. ``Frame.t_s`` is ``time.monotonic()`` when the
picture was taken if the source knows it (``Frame.stamped``), else at arrival.
"""

from __future__ import annotations

import abc
import asyncio
import contextlib
import time
from dataclasses import dataclass

import numpy as np
import structlog

log = structlog.get_logger(__name__)


class SourceError(RuntimeError):
    """The camera cannot be opened or read."""


@dataclass(frozen=True, slots=True)
class Frame:
    image: np.ndarray  # BGR uint8 (height, width, 3)
    t_s: float  # time.monotonic() when it was taken (if the source knows), else when it arrived
    seq: int  # 1, 2, 3... per source
    stamped: bool = False  # t_s is when it was taken: no latency to allow for


class FrameSource(abc.ABC):
    def __init__(self, name: str) -> None:
        self.name = name
        self._latest: Frame | None = None
        self._seq = 0
        self._returned = 0
        self._new = asyncio.Event()
        self._task: asyncio.Task[None] | None = None
        self._error: BaseException | None = None

    # ----------------------------------------------------------------- for subclasses

    @abc.abstractmethod
    async def _run(self) -> None:
        """Read frames until cancelled, calling ``_publish`` for each."""

    def _publish(self, image: np.ndarray, t_s: float | None = None) -> None:
        """``t_s``: when the picture was taken, if the source knows (default: now, on arrival)."""
        self._seq += 1
        self._latest = Frame(
            image=image,
            t_s=time.monotonic() if t_s is None else t_s,
            seq=self._seq,
            stamped=t_s is not None,
        )
        self._new.set()

    # ----------------------------------------------------------------- for users

    async def start(self) -> None:
        if self._task is None:
            self._task = asyncio.create_task(self._guarded(), name=f"camera {self.name}")

    async def _guarded(self) -> None:
        try:
            await self._run()
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # kept for read() to raise: a camera fault must not pass silently
            self._error = exc
            log.error("camera_source_failed", source=self.name, error=str(exc))
            self._new.set()

    @property
    def latest(self) -> Frame | None:
        return self._latest

    async def read(self, timeout_s: float = 2.0) -> Frame | None:
        """The next frame newer than the last one returned; None on timeout."""
        await self.start()
        deadline = time.monotonic() + timeout_s
        while True:
            if self._error is not None:
                raise SourceError(f"camera {self.name}: {self._error}") from self._error
            frame = self._latest
            if frame is not None and frame.seq > self._returned:
                self._returned = frame.seq
                return frame
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            self._new.clear()
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(remaining):
                    await self._new.wait()

    async def close(self) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await self._task
            self._task = None

    async def __aenter__(self) -> FrameSource:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()
