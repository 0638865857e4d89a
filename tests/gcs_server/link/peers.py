"""The GCS link's peers in tests: a lightweight fake agent and a browser, over real WebSockets.

The fake agent speaks ``skydrop_contracts.link`` and nothing more (the agent
is not the subject here); the browser reads ``skydrop_contracts.live`` frames.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
from collections.abc import Callable
from typing import Any, TypeVar

from pydantic import BaseModel
from websockets.asyncio.client import ClientConnection, connect
from websockets.exceptions import ConnectionClosed

from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.link import (
    AGENT_LINK_PATH,
    PROTOCOL_VERSION,
    Event,
    Hello,
    Telemetry,
    Welcome,
    encode,
    parse_gcs_message,
)
from skydrop_contracts.live import LIVE_PATH

M = TypeVar("M", bound=BaseModel)
#: Generous: a loaded 2-core machine can be slow; a passing test never waits this long.
TIMEOUT_S = 15.0


class Closed(Exception):
    def __init__(self, code: int | None, reason: str) -> None:
        super().__init__(f"closed {code}: {reason}")
        self.code = code
        self.reason = reason


class _Inbox:
    """Frames read in the background; ``take`` finds the first that matches, keeping the rest."""

    def __init__(self, ws: ClientConnection, parse: Callable[[str | bytes], list[Any]]) -> None:
        self.ws = ws
        self._parse = parse
        self._items: list[Any] = []
        self._changed = asyncio.Event()
        self.closed: Closed | None = None
        self._task = asyncio.create_task(self._read())

    async def _read(self) -> None:
        try:
            async for raw in self.ws:
                self._items.extend(self._parse(raw))
                self._changed.set()
        except ConnectionClosed:
            pass
        self.closed = Closed(self.ws.close_code, self.ws.close_reason or "")
        self._changed.set()

    async def take(self, match: Callable[[Any], bool], timeout_s: float = TIMEOUT_S) -> Any:
        async with asyncio.timeout(timeout_s):
            while True:
                for index, item in enumerate(self._items):
                    if match(item):
                        return self._items.pop(index)
                if self.closed is not None:
                    raise self.closed
                self._changed.clear()
                await self._changed.wait()

    def pending(self, match: Callable[[Any], bool]) -> list[Any]:
        return [item for item in self._items if match(item)]

    async def wait_closed(self, timeout_s: float = TIMEOUT_S) -> Closed:
        async with asyncio.timeout(timeout_s):
            await self._task
        assert self.closed is not None
        return self.closed

    async def aclose(self) -> None:
        await self.ws.close()
        with contextlib.suppress(asyncio.CancelledError, TimeoutError):
            async with asyncio.timeout(TIMEOUT_S):
                await self._task


class FakeAgent:
    """One agent connection: ``hello`` on connect, then whatever the test sends."""

    def __init__(self, inbox: _Inbox, welcome: Welcome | None, token: str | None) -> None:
        self.inbox = inbox
        self.welcome = welcome
        self.token = token
        self._seq = 0
        self._event_seq = 0

    @classmethod
    async def connect(
        cls,
        base_url: str,
        token: str | None,
        hello: Hello | None = None,
        *,
        expect_welcome: bool = True,
    ) -> FakeAgent:
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        ws = await connect(
            base_url.replace("http://", "ws://") + AGENT_LINK_PATH,
            additional_headers=headers,
            max_size=None,
        )
        inbox = _Inbox(ws, lambda raw: [parse_gcs_message(raw)])
        hello = hello or Hello(
            protocol_version=PROTOCOL_VERSION, agent_version="fake-1", state=AgentState.IDLE
        )
        await ws.send(encode(hello))
        agent = cls(inbox, None, token)
        if expect_welcome:
            agent.welcome = await agent.expect(Welcome)
        return agent

    async def send(self, message: BaseModel) -> None:
        await self.inbox.ws.send(encode(message))

    async def send_raw(self, raw: str) -> None:
        await self.inbox.ws.send(raw)

    async def expect(self, kind: type[M], where: Callable[[M], bool] = lambda _: True) -> M:
        found: M = await self.inbox.take(lambda m: isinstance(m, kind) and where(m))
        return found

    def received(self, kind: type[M]) -> list[M]:
        return self.inbox.pending(lambda m: isinstance(m, kind))

    def telemetry(self, **fields: Any) -> Telemetry:
        self._seq += 1
        values: dict[str, Any] = {
            "seq": self._seq,
            "state": AgentState.IDLE,
            "autopilot_connected": True,
            "lat_deg": 36.3831,
            "lon_deg": 127.3663,
            "alt_amsl_m": 72.0,
            **fields,
        }
        return Telemetry(**values)

    def event(
        self, kind: EventKind, state: AgentState, delivery_id: int | None, **fields: Any
    ) -> Event:
        self._event_seq += 1
        return Event(seq=self._event_seq, kind=kind, state=state, delivery_id=delivery_id, **fields)

    async def wait_closed(self) -> Closed:
        return await self.inbox.wait_closed()

    async def close(self) -> None:
        await self.inbox.aclose()


def _live_items(raw: str | bytes) -> list[dict[str, Any]]:
    frame = json.loads(raw)
    assert isinstance(frame, list), f"a live frame is a JSON array, got {frame!r:.200}"
    return frame


class Browser:
    """A live-stream subscriber: each item is one decoded live message (a dict)."""

    def __init__(self, inbox: _Inbox) -> None:
        self.inbox = inbox

    @classmethod
    async def connect(
        cls, base_url: str, query: str = "", headers: dict[str, str] | None = None
    ) -> Browser:
        url = base_url.replace("http://", "ws://") + LIVE_PATH + (f"?{query}" if query else "")
        ws = await connect(url, additional_headers=headers or {}, max_size=None)
        return cls(_Inbox(ws, _live_items))

    async def expect(self, kind: str, timeout_s: float = TIMEOUT_S, **where: Any) -> dict[str, Any]:
        def match(item: dict[str, Any]) -> bool:
            return item["type"] == kind and all(
                _get(item, key) == value for key, value in where.items()
            )

        found: dict[str, Any] = await self.inbox.take(match, timeout_s)
        return found

    def received(self, kind: str) -> list[dict[str, Any]]:
        return self.inbox.pending(lambda item: item["type"] == kind)

    async def subscribe(self, vehicle_ids: list[int] | None) -> None:
        await self.inbox.ws.send(json.dumps({"type": "subscribe", "vehicle_ids": vehicle_ids}))

    async def wait_closed(self) -> Closed:
        return await self.inbox.wait_closed()

    async def close(self) -> None:
        await self.inbox.aclose()


def _get(item: dict[str, Any], dotted: str) -> Any:
    """``telemetry__seq`` → item["telemetry"]["seq"]."""
    value: Any = item
    for part in dotted.split("__"):
        value = value.get(part) if isinstance(value, dict) else None
    return value
