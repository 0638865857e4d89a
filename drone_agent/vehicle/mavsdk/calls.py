"""How the capabilities run a MAVSDK command: only while connected, under a timeout, sent
again when no answer came, and with ``MavsdkError`` turned into a failed ``Result`` (a refused
command is a value, never an exception that unwinds the control loop)."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Awaitable, Callable
from typing import Any

import structlog
from mavsdk.asyncio import MavsdkError

from ..base import Result

log = structlog.get_logger(__name__)

COMMAND_TIMEOUT_S = 10.0
#: Tries of a command the autopilot did not answer. MAVSDK gives up after its own few
#: retransmissions (about 2 s); on a busy link (a saturated companion computer, a radio's
#: burst of loss) the ACK is then lost or late, not the command refused. Every command sent
#: this way is idempotent (a mode, a position, a home), so sending it again is safe; a transfer
#: with its own protocol (the mission upload) passes ``attempts=1`` and retries its own way.
COMMAND_ATTEMPTS = 3

#: A telemetry subscription and what folds each of its samples into the cached state.
Stream = tuple[Callable[[], AsyncIterator[Any]], Callable[[Any], None]]


class Commands:
    """Runs commands for one capability; ``connected`` says whether the autopilot is there."""

    def __init__(self, connected: Callable[[], bool]) -> None:
        self.connected = connected

    async def __call__(
        self,
        what: str,
        call: Callable[[], Awaitable[Any]],
        timeout_s: float = COMMAND_TIMEOUT_S,
        attempts: int = COMMAND_ATTEMPTS,
    ) -> Result:
        if not self.connected():
            return Result.failure(f"{what}: autopilot not connected")
        try:
            async with asyncio.timeout(timeout_s):
                await resend_unanswered(what, call, attempts)
        except MavsdkError as exc:
            return Result.failure(f"{what}: {exc}")
        except TimeoutError:
            return Result.failure(f"{what}: no answer within {timeout_s:.0f} s")
        return Result.success()


async def resend_unanswered(
    what: str, call: Callable[[], Awaitable[Any]], attempts: int = COMMAND_ATTEMPTS
) -> Any:
    """``call``, again while MAVSDK reports that no answer came, ``attempts`` times in all."""
    for attempt in range(1, attempts):
        try:
            return await call()
        except MavsdkError as exc:
            if not unanswered(exc):
                raise
            log.warning("command unanswered: sending it again", command=what, attempt=attempt)
    return await call()


def unanswered(exc: MavsdkError) -> bool:
    """Whether MAVSDK gave up waiting for the autopilot's answer (every plugin's ``TIMEOUT``
    result), as against the autopilot refusing."""
    result = getattr(exc, "result", None)
    return getattr(result, "name", None) == "TIMEOUT"
