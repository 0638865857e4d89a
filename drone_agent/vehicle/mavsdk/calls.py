"""How the capabilities run a MAVSDK command: only while connected, under a timeout, and with
``MavsdkError`` turned into a failed ``Result`` (a refused command is a value, never an
exception that unwinds the control loop)."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Awaitable, Callable
from typing import Any

from mavsdk.asyncio import MavsdkError

from ..base import Result

COMMAND_TIMEOUT_S = 10.0

#: A telemetry subscription and what folds each of its samples into the cached state.
Stream = tuple[Callable[[], AsyncIterator[Any]], Callable[[Any], None]]


class Commands:
    """Runs commands for one capability; ``connected`` says whether the autopilot is there."""

    def __init__(self, connected: Callable[[], bool]) -> None:
        self.connected = connected

    async def __call__(
        self, what: str, call: Callable[[], Awaitable[Any]], timeout_s: float = COMMAND_TIMEOUT_S
    ) -> Result:
        if not self.connected():
            return Result.failure(f"{what}: autopilot not connected")
        try:
            async with asyncio.timeout(timeout_s):
                await call()
        except MavsdkError as exc:
            return Result.failure(f"{what}: {exc}")
        except TimeoutError:
            return Result.failure(f"{what}: no answer within {timeout_s:.0f} s")
        return Result.success()
