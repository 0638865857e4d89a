"""Browser fan-out: one hub subscription per process feeds every browser socket of the process.

Each live message (``skydrop_contracts.live``) travels on ``topics.LIVE`` in an
envelope, ``"<type> <vehicle id or ->\\n<json>"``, so the fan-out routes it
without parsing the JSON. ``LiveFanout`` takes whatever arrived in one go,
keeps the latest telemetry and presence per vehicle (for the ``state``
message of a new socket) and appends the messages to the outbox of every
``LiveClient`` that wants their vehicle. A client's writer sends what queued
up as one JSON-array frame, at most one frame per ``MIN_FRAME_INTERVAL_S``:
a burst costs one WebSocket frame per browser, not one per message, and an
idle stream adds no delay. A browser that falls behind gets only each
vehicle's newest telemetry.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Iterable
from typing import NamedTuple

import structlog

from skydrop_contracts.link import utc_now
from skydrop_contracts.live import LiveDropped

from . import topics
from .base import Hub, Subscription

log = structlog.get_logger(__name__)

#: A browser gets at most one frame per this many seconds.
MIN_FRAME_INTERVAL_S = 0.02
#: Queued messages past which a lagging browser gets only the newest telemetry of each vehicle.
MAX_QUEUED = 500
#: Queued messages (not telemetry, which is superseded) past which the browser is cut off.
MAX_BACKLOG = 10 * MAX_QUEUED


class Item(NamedTuple):
    kind: str
    vehicle_id: int | None
    text: str


def envelope(kind: str, vehicle_id: int | None, text: str) -> str:
    return f"{kind} {'-' if vehicle_id is None else vehicle_id}\n{text}"


def open_envelope(payload: str) -> Item:
    """Raises ``ValueError`` for a payload that is not an envelope."""
    head, newline, text = payload.partition("\n")
    kind, _, vehicle = head.partition(" ")
    if not newline or not kind or not vehicle:
        raise ValueError("not a live envelope")
    return Item(kind, None if vehicle == "-" else int(vehicle), text)


class SlowClient(RuntimeError):
    """The browser read so slowly that messages other than telemetry piled up."""


class LiveClient:
    """The outbox of one browser socket."""

    def __init__(self, vehicle_ids: Iterable[int] | None) -> None:
        self.vehicle_ids: frozenset[int] | None = (
            None if vehicle_ids is None else frozenset(vehicle_ids)
        )
        self._outbox: list[Item] = []
        self._ready = asyncio.Event()
        self._dropped = 0
        self._sent_s = 0.0

    def wants(self, vehicle_id: int | None) -> bool:
        return self.vehicle_ids is None or vehicle_id is None or vehicle_id in self.vehicle_ids

    def offer(self, items: list[Item]) -> None:
        """Queue the items this browser wants, in order."""
        ids = self.vehicle_ids
        if ids is not None:
            items = [item for item in items if item.vehicle_id is None or item.vehicle_id in ids]
        if not items:
            return
        self._outbox.extend(items)
        if len(self._outbox) > MAX_QUEUED:
            self._supersede()
        self._ready.set()

    async def next_frame(self) -> str:
        """The next frame to send: a JSON array of what queued up; raises ``SlowClient``."""
        await self._ready.wait()
        wait_s = self._sent_s + MIN_FRAME_INTERVAL_S - time.monotonic()
        if wait_s > 0:
            await asyncio.sleep(wait_s)
        if len(self._outbox) > MAX_BACKLOG:
            raise SlowClient(f"{len(self._outbox)} messages queued for this browser")
        items, self._outbox = self._outbox, []
        self._ready.clear()
        parts = [item.text for item in items]
        if self._dropped:
            parts.insert(0, LiveDropped(count=self._dropped).model_dump_json())
            self._dropped = 0
        self._sent_s = time.monotonic()
        return "[" + ",".join(parts) + "]"

    def _supersede(self) -> None:
        """Keep only the newest queued telemetry of each vehicle (the browser lags)."""
        newest: dict[int | None, int] = {}
        for index, item in enumerate(self._outbox):
            if item.kind == "telemetry":
                newest[item.vehicle_id] = index
        kept = [
            item
            for index, item in enumerate(self._outbox)
            if item.kind != "telemetry" or newest[item.vehicle_id] == index
        ]
        self._dropped += len(self._outbox) - len(kept)
        self._outbox = kept


class LiveFanout:
    def __init__(self, hub: Hub) -> None:
        self._hub = hub
        self._clients: set[LiveClient] = set()
        self._telemetry: dict[int, str] = {}
        self._presence: dict[int, str] = {}
        self._subscription: Subscription | None = None
        self._task: asyncio.Task[None] | None = None

    async def start(self) -> None:
        self._subscription = await self._hub.subscribe([topics.LIVE], maxsize=50_000)
        self._task = asyncio.create_task(self._pump(self._subscription), name="live-fanout")

    async def aclose(self) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
        if self._subscription is not None:
            await self._subscription.aclose()

    def connect(self, vehicle_ids: Iterable[int] | None) -> LiveClient:
        client = LiveClient(vehicle_ids)
        self._clients.add(client)
        return client

    def disconnect(self, client: LiveClient) -> None:
        self._clients.discard(client)

    def state_message(self, client: LiveClient, stored_presence: dict[int, str]) -> str:
        """The ``state`` message for ``client``: cached presence (else ``stored_presence``) and telemetry."""
        presence = {**stored_presence, **self._presence}
        vehicles = [text for vid, text in sorted(presence.items()) if client.wants(vid)]
        telemetry = [text for vid, text in sorted(self._telemetry.items()) if client.wants(vid)]
        return (
            f'{{"type":"state","server_time":"{utc_now().isoformat()}",'
            f'"vehicles":[{",".join(vehicles)}],"telemetry":[{",".join(telemetry)}]}}'
        )

    def known_vehicles(self) -> set[int]:
        return set(self._presence)

    async def _pump(self, subscription: Subscription) -> None:
        while True:
            batch = [await subscription.get()]
            while (more := subscription.get_nowait()) is not None:
                batch.append(more)
            items: list[Item] = []
            for message in batch:
                try:
                    item = open_envelope(message.payload)
                except ValueError:
                    log.error("live_message_malformed", payload=message.payload[:200])
                    continue
                if item.vehicle_id is not None:
                    if item.kind == "telemetry":
                        self._telemetry[item.vehicle_id] = item.text
                    elif item.kind == "presence":
                        self._presence[item.vehicle_id] = item.text
                items.append(item)
            for client in self._clients:
                client.offer(items)
