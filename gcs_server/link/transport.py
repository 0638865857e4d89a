"""The transport an agent session speaks over (a WebSocket in ``api/ws.py``), as the session sees it."""

from __future__ import annotations

from typing import Literal, Protocol

#: ``LinkError.code`` values.
ErrorCode = Literal["bad_message", "unauthorized", "protocol_version", "too_large", "internal"]


class Disconnected(Exception):
    """The agent's socket is closed."""


class AgentSocket(Protocol):
    async def receive(self) -> str | bytes:
        """The next frame; raises ``Disconnected``."""
        ...

    async def send(self, text: str) -> None:
        """Send one text frame; raises ``Disconnected``."""
        ...

    async def close(self, code: int, reason: str) -> None: ...
