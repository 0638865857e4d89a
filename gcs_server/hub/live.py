"""Browser fan-out, coalesced per tick: each vehicle's latest telemetry, every other message.

Each GCS process's ``LiveBatcher`` collects the live messages
(``skydrop_contracts.live``) its parts publish and sends them on ``topics.LIVE``
as one hub message per tick (``Settings.live_frame_hz``): the messages in the
order they happened, except that a vehicle's telemetry appears once, the
latest, at the place of the latest (``Coalescer``). A newer telemetry of the
same vehicle is the only thing that ever supersedes a message; events,
commands, presence and the rest all travel. The batch is packed as items
``"<type> <vehicle id or -> <length>\\n<json>"`` end to end (``pack``), so
nothing on the way parses the JSON.

``LiveFanout`` (one per process) takes the batches of every process, keeps the
latest telemetry and presence per vehicle (for the ``state`` message of a new
socket), and at most every ``MIN_FRAME_INTERVAL_S`` builds one JSON-array frame
per vehicle filter and hands that same text to every ``LiveClient`` with that
filter. A browser still writing its previous frame when the next comes is
lagging: its frames merge into one, where a vehicle's newer telemetry replaces
the older (counted in ``dropped``), so it never gets a stale sample after a
newer one; if messages other than telemetry pile up past ``MAX_BACKLOG`` it is
cut off (close 1013) and reconnects to a fresh ``state``.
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
from .base import Hub, HubError, Subscription

log = structlog.get_logger(__name__)

#: A browser gets at most one frame per this many seconds (batches of several processes merge).
MIN_FRAME_INTERVAL_S = 0.01
#: Queued messages other than telemetry (which is superseded) past which a browser is cut off.
MAX_BACKLOG = 5000
#: At most one warning per this many seconds while the hub refuses batches.
_WARN_EVERY_S = 5.0

TELEMETRY = "telemetry"


class Item(NamedTuple):
    kind: str
    vehicle_id: int | None
    text: str


def pack(items: Iterable[Item]) -> str:
    """One hub payload of live items, in order (``unpack`` reads it)."""
    return "".join(
        f"{kind} {'-' if vid is None else vid} {len(text)}\n{text}" for kind, vid, text in items
    )


def unpack(payload: str) -> list[Item]:
    """The items of a ``pack`` payload; raises ``ValueError`` for one that is not."""
    items: list[Item] = []
    at, end = 0, len(payload)
    while at < end:
        newline = payload.index("\n", at)
        head = payload[at:newline].split(" ")
        if len(head) != 3 or not head[0]:
            raise ValueError("not a live item header")
        kind, vehicle, length = head[0], head[1], int(head[2])
        at = newline + 1 + length
        if length < 0 or at > end:
            raise ValueError("a live item runs past the payload")
        items.append(
            Item(kind, None if vehicle == "-" else int(vehicle), payload[newline + 1 : at])
        )
    return items


class Coalescer:
    """Live items in order, where a vehicle's newer telemetry replaces its older (at the newer's place)."""

    __slots__ = ("_items", "_telemetry_at", "others", "superseded")

    def __init__(self) -> None:
        self._items: list[Item | None] = []
        self._telemetry_at: dict[int, int] = {}
        self.superseded = 0
        #: Items other than telemetry held now.
        self.others = 0

    def __bool__(self) -> bool:
        return bool(self._items)

    def add(self, item: Item) -> None:
        vehicle_id = item.vehicle_id
        if item.kind == TELEMETRY and vehicle_id is not None:
            at = self._telemetry_at.get(vehicle_id)
            if at is not None:
                self._items[at] = None
                self.superseded += 1
            self._telemetry_at[vehicle_id] = len(self._items)
        else:
            self.others += 1
        self._items.append(item)

    def extend(self, items: Iterable[Item]) -> None:
        for item in items:
            self.add(item)

    def take(self) -> tuple[list[Item], int]:
        """The items held, in order, and how many telemetry items were superseded; empties it."""
        items = [item for item in self._items if item is not None]
        superseded = self.superseded
        self._items, self._telemetry_at = [], {}
        self.superseded = self.others = 0
        return items, superseded


class LiveBatcher:
    """This process's live messages, one hub message per tick; the hub down costs updates only."""

    def __init__(self, hub: Hub, tick_s: float) -> None:
        self._hub = hub
        self._tick_s = tick_s
        self._pending = Coalescer()
        self._wake = asyncio.Event()
        self._task: asyncio.Task[None] | None = None
        self._published_s = -tick_s
        self._lost = 0
        self._warned_at = -_WARN_EVERY_S

    def add(self, item: Item) -> None:
        self._pending.add(item)
        self._wake.set()

    async def start(self) -> None:
        self._task = asyncio.create_task(self._run(), name="live-batcher")

    async def aclose(self) -> None:
        """Stop ticking and publish what is still pending."""
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None
        await self.flush()

    async def flush(self) -> None:
        items, _ = self._pending.take()
        self._wake.clear()
        if not items:
            return
        self._published_s = time.monotonic()
        try:
            await self._hub.publish(topics.LIVE, pack(items))
        except HubError as exc:
            self._lost += len(items)
            if self._published_s - self._warned_at >= _WARN_EVERY_S:
                self._warned_at = self._published_s
                log.warning("live_publish_failed", error=str(exc), lost=self._lost)

    async def _run(self) -> None:
        while True:
            await self._wake.wait()
            # One batch per tick under load; after a quiet spell the first message goes at once.
            wait_s = self._published_s + self._tick_s - time.monotonic()
            if wait_s > 0:
                await asyncio.sleep(wait_s)
            await self.flush()


class SlowClient(RuntimeError):
    """The browser read so slowly that messages other than telemetry piled up."""


class LiveClient:
    """The outbox of one browser socket: the next frame, shared with its peers until it lags."""

    def __init__(self, vehicle_ids: Iterable[int] | None) -> None:
        self.vehicle_ids: frozenset[int] | None = (
            None if vehicle_ids is None else frozenset(vehicle_ids)
        )
        self._frame: str | None = None
        self._frame_items: list[Item] = []
        self._lagging: Coalescer | None = None
        self._ready = asyncio.Event()

    def wants(self, vehicle_id: int | None) -> bool:
        return self.vehicle_ids is None or vehicle_id is None or vehicle_id in self.vehicle_ids

    def offer(self, items: list[Item], frame: str) -> None:
        """The next frame (``frame`` is ``items`` as a JSON array); merged into a waiting one."""
        if self._lagging is not None:
            self._lagging.extend(items)
        elif self._frame is None:
            self._frame, self._frame_items = frame, items
        else:  # the previous frame is still waiting: one frame of both, newest telemetry only
            self._lagging = Coalescer()
            self._lagging.extend(self._frame_items)
            self._lagging.extend(items)
            self._frame, self._frame_items = None, []
        self._ready.set()

    async def next_frame(self) -> str:
        """The next frame to send; raises ``SlowClient``."""
        await self._ready.wait()
        self._ready.clear()
        lagging, self._lagging = self._lagging, None
        if lagging is None:
            frame, self._frame, self._frame_items = self._frame or "[]", None, []
            return frame
        if lagging.others > MAX_BACKLOG:
            raise SlowClient(f"{lagging.others} messages queued for this browser")
        items, superseded = lagging.take()
        parts = [item.text for item in items]
        if superseded:
            parts.insert(0, LiveDropped(count=superseded).model_dump_json())
        return "[" + ",".join(parts) + "]"


class LiveFanout:
    def __init__(self, hub: Hub) -> None:
        self._hub = hub
        self._clients: set[LiveClient] = set()
        self._telemetry: dict[int, str] = {}
        self._presence: dict[int, str] = {}
        self._pending = Coalescer()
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

    def _take_in(self, payload: str) -> None:
        try:
            items = unpack(payload)
        except ValueError:
            log.error("live_message_malformed", payload=payload[:200])
            return
        for item in items:
            if item.vehicle_id is not None:
                if item.kind == TELEMETRY:
                    self._telemetry[item.vehicle_id] = item.text
                elif item.kind == "presence":
                    self._presence[item.vehicle_id] = item.text
            self._pending.add(item)

    async def _pump(self, subscription: Subscription) -> None:
        sent_s = -MIN_FRAME_INTERVAL_S
        while True:
            self._take_in((await subscription.get()).payload)
            wait_s = sent_s + MIN_FRAME_INTERVAL_S - time.monotonic()
            if wait_s > 0:
                await asyncio.sleep(wait_s)
            while (more := subscription.get_nowait()) is not None:
                self._take_in(more.payload)
            sent_s = time.monotonic()
            self._send(self._pending.take()[0])

    def _send(self, items: list[Item]) -> None:
        """One frame per vehicle filter, the same text for every browser with that filter."""
        frames: dict[frozenset[int] | None, tuple[list[Item], str]] = {}
        for client in self._clients:
            key = client.vehicle_ids
            built = frames.get(key)
            if built is None:
                mine = (
                    items
                    if key is None
                    else [i for i in items if i.vehicle_id is None or i.vehicle_id in key]
                )
                built = frames[key] = (mine, "[" + ",".join(i.text for i in mine) + "]")
            if built[0]:
                client.offer(*built)
