"""The agent's side of the agent link: dial out to the GCS and stay connected.

The agent opens one WebSocket to ``<gcs>/api/agent/link`` with its vehicle
token (``Authorization: Bearer``), says ``hello`` (protocol version, state,
delivery, applied command ids) and waits for ``welcome``. Then, until the link
drops:

* every unacked message in the outbox is sent (oldest first), again after
  ``event_resend_s`` without an ack, and all again after a reconnect;
* GCS messages are dispatched to the ``LinkHandler`` one at a time in arrival
  order (acks are applied at once); a malformed, unknown or oversized frame is
  logged and dropped, never fatal;
* WebSocket pings keep the link alive and measure its latency.

A dropped link is redialled with jittered exponential backoff; a refused
token, a disabled vehicle, a protocol mismatch or a replaced connection
(close codes 4401/4403/4400/4409) wait the longest backoff between tries.
"""

from __future__ import annotations

import asyncio
import contextlib
import random
import time
from collections.abc import Callable
from typing import Protocol

import structlog
from pydantic import BaseModel, ValidationError
from websockets.asyncio.client import ClientConnection, connect
from websockets.exceptions import ConnectionClosed, InvalidHandshake, InvalidURI

from skydrop_contracts.link import (
    CLOSE_FORBIDDEN,
    CLOSE_PROTOCOL,
    CLOSE_REPLACED,
    CLOSE_UNAUTHORIZED,
    MAX_MESSAGE_BYTES,
    PROTOCOL_VERSION,
    AgentAck,
    AssignDelivery,
    Command,
    CommandResult,
    GcsAck,
    Hello,
    LinkError,
    RequestSnapshot,
    Snapshot,
    Telemetry,
    UpdateFence,
    Welcome,
    encode,
    parse_gcs_message,
)

from .config import LinkSettings

log = structlog.get_logger(__name__)

#: What the GCS sends for the handler, in arrival order.
Inbound = AssignDelivery | UpdateFence | Command | RequestSnapshot

#: Close codes after which retrying at once cannot help (or would fight a newer connection).
_FINAL_CLOSE_CODES = frozenset(
    {CLOSE_UNAUTHORIZED, CLOSE_FORBIDDEN, CLOSE_PROTOCOL, CLOSE_REPLACED}
)


class LinkHandler(Protocol):
    async def hello(self) -> Hello: ...
    async def on_assign(self, message: AssignDelivery) -> None: ...
    async def on_fence(self, message: UpdateFence) -> None: ...
    async def on_command(self, message: Command) -> CommandResult: ...
    async def on_snapshot_request(self, message: RequestSnapshot) -> Snapshot | None: ...
    async def on_link_change(self, up: bool, down_s: float | None) -> None: ...


class OutboxReader(Protocol):
    async def pending(self, limit: int = 500) -> list[tuple[str, str]]: ...
    async def ack(self, message_id: str) -> bool: ...


class Backoff:
    """Exponential reconnect delays, jittered (half to full), capped."""

    def __init__(
        self, min_s: float, max_s: float, jitter: Callable[[], float] = random.random
    ) -> None:
        self.min_s, self.max_s = min_s, max_s
        self._jitter = jitter
        self.attempt = 0

    def next_s(self) -> float:
        delay = min(self.max_s, self.min_s * 2 ** min(self.attempt, 16))
        self.attempt += 1
        return delay * (0.5 + 0.5 * self._jitter())

    def reset(self) -> None:
        self.attempt = 0

    def longest(self) -> None:
        self.attempt = 64


class Refused(Exception):
    """The GCS refused the hello (token or protocol): do not hammer it."""


class GcsLink:
    def __init__(
        self,
        url: str,
        token: str,
        settings: LinkSettings,
        outbox: OutboxReader,
        handler: LinkHandler,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._url = url
        self._token = token
        self._settings = settings
        self._outbox = outbox
        self._handler = handler
        self._clock = clock
        self._ws: ClientConnection | None = None
        self._send_lock = asyncio.Lock()
        self._outbox_changed = asyncio.Event()
        self._down_since: float | None = clock()
        self._came_up = False
        self.backoff = Backoff(settings.reconnect_min_s, settings.reconnect_max_s)
        self.vehicle_id: int | None = None
        self.dropped_frames = 0

    # ----------------------------------------------------------------- state

    @property
    def connected(self) -> bool:
        return self._ws is not None

    def down_for_s(self) -> float | None:
        """Seconds since the link went down (or since start, if never up); None while up."""
        return None if self._down_since is None else self._clock() - self._down_since

    def latency_ms(self) -> float | None:
        ws = self._ws
        if ws is None or not ws.latency:
            return None
        return round(ws.latency * 1000.0, 1)

    def notify_outbox(self) -> None:
        self._outbox_changed.set()

    async def send_telemetry(self, telemetry: Telemetry) -> bool:
        """Best effort: telemetry is dropped while the link is down (it is live data, not history)."""
        return await self._send(telemetry)

    # ----------------------------------------------------------------- main loop

    async def run(self) -> None:
        """Dial, serve, redial: exponential backoff with jitter, started afresh by every link that came up.

        So a GCS restart costs its own downtime plus at most ``reconnect_max_s``, whatever
        the link went through before; a refusal (token, protocol) waits the longest.
        """
        while True:
            self._came_up = False
            refused = False
            try:
                await self._session()
            except Refused as exc:
                log.error("GCS refused the agent", reason=str(exc))
                refused = True
            except ConnectionClosed as exc:
                code = exc.rcvd.code if exc.rcvd else None
                log.info("GCS link closed", code=code, reason=exc.rcvd.reason if exc.rcvd else None)
                refused = code in _FINAL_CLOSE_CODES
            except (OSError, InvalidHandshake, InvalidURI, TimeoutError) as exc:
                log.info("GCS link unavailable", error=repr(exc))
            if refused:
                self.backoff.longest()
            elif self._came_up:
                self.backoff.reset()
            await asyncio.sleep(self.backoff.next_s())

    async def _session(self) -> None:
        s = self._settings
        async with connect(
            self._url,
            additional_headers={"Authorization": f"Bearer {self._token}"},
            # Frames above the protocol limit reach us so we can log and drop them without losing the link.
            max_size=4 * MAX_MESSAGE_BYTES,
            ping_interval=s.ping_interval_s,
            ping_timeout=s.ping_timeout_s,
            open_timeout=s.hello_timeout_s,
            close_timeout=2.0,
        ) as ws:
            hello = await self._handler.hello()
            await ws.send(encode(hello))
            async with asyncio.timeout(s.hello_timeout_s):
                welcome = await self._await_welcome(ws)
            down_s = (
                self.down_for_s() if self.vehicle_id is not None else None
            )  # None: first link since start
            self.vehicle_id = welcome.vehicle_id
            self._ws = ws
            self._down_since = None
            self._came_up = True
            log.info("GCS link up", vehicle_id=welcome.vehicle_id, vehicle=welcome.vehicle_name)
            try:
                await self._handler.on_link_change(True, down_s)
                await self._serve(ws)
            finally:
                self._ws = None
                self._down_since = self._clock()
                log.info("GCS link down")
                with contextlib.suppress(Exception):
                    await self._handler.on_link_change(False, None)

    async def _await_welcome(self, ws: ClientConnection) -> Welcome:
        async for raw in ws:
            message = self._parse(raw)
            if isinstance(message, Welcome):
                if message.protocol_version != PROTOCOL_VERSION:
                    raise Refused(
                        f"GCS speaks protocol {message.protocol_version}, agent {PROTOCOL_VERSION}"
                    )
                return message
            if isinstance(message, LinkError):
                if message.code in ("unauthorized", "protocol_version"):
                    raise Refused(f"{message.code}: {message.message}")
                log.warning("GCS error before welcome", code=message.code, message=message.message)
        raise ConnectionClosed(None, None)

    async def _serve(self, ws: ClientConnection) -> None:
        inbox: asyncio.Queue[Inbound] = asyncio.Queue()
        tasks = {
            asyncio.create_task(self._read(ws, inbox)),
            asyncio.create_task(self._dispatch_in_order(inbox)),
            asyncio.create_task(self._pump()),
        }
        try:
            done, _ = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
            for task in done:
                task.result()
        finally:
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)

    # ----------------------------------------------------------------- reading

    def _parse(self, raw: str | bytes) -> BaseModel | None:
        if len(raw) > MAX_MESSAGE_BYTES:
            self.dropped_frames += 1
            log.warning(
                "oversized frame from the GCS dropped", size=len(raw), limit=MAX_MESSAGE_BYTES
            )
            return None
        try:
            return parse_gcs_message(raw)
        except (ValidationError, ValueError) as exc:
            self.dropped_frames += 1
            log.warning("malformed frame from the GCS dropped", error=str(exc)[:300])
            return None

    async def _read(self, ws: ClientConnection, inbox: asyncio.Queue[Inbound]) -> None:
        async for raw in ws:
            message = self._parse(raw)
            if message is None:
                continue
            if isinstance(message, GcsAck):
                await self._outbox.ack(message.ref_id)
            elif isinstance(message, LinkError):
                log.warning(
                    "GCS reported an error",
                    code=message.code,
                    message=message.message,
                    ref_id=message.ref_id,
                )
            elif isinstance(message, Inbound):
                inbox.put_nowait(message)

    async def _dispatch_in_order(self, inbox: asyncio.Queue[Inbound]) -> None:
        """One at a time, in arrival order: a ``start`` right after its ``assign_delivery`` must follow it.

        A snapshot (camera and detector: a second or more) is taken beside the queue so that
        it never delays a command; while one is being taken, further requests share it.
        """
        snapshot: asyncio.Task[None] | None = None
        try:
            while True:
                message = await inbox.get()
                if not isinstance(message, RequestSnapshot):
                    await self._dispatch(message)
                elif snapshot is None or snapshot.done():
                    snapshot = asyncio.create_task(self._dispatch(message), name="snapshot")
        finally:
            if snapshot is not None:
                snapshot.cancel()

    async def _dispatch(self, message: Inbound) -> None:
        try:
            if isinstance(message, AssignDelivery):
                await self._send(AgentAck(ref_id=message.id))
                await self._handler.on_assign(message)
            elif isinstance(message, UpdateFence):
                await self._send(AgentAck(ref_id=message.id))
                await self._handler.on_fence(message)
            elif isinstance(message, Command):
                await self._send(await self._handler.on_command(message))
            else:
                snapshot = await self._handler.on_snapshot_request(message)
                if snapshot is not None:
                    await self._send(snapshot)
        except Exception:
            log.exception("handling a GCS message failed", type=message.type)

    # ----------------------------------------------------------------- writing

    async def _send(self, message: BaseModel) -> bool:
        return await self._send_raw(encode(message))

    async def _send_raw(self, text: str) -> bool:
        ws = self._ws
        if ws is None:
            return False
        try:
            async with self._send_lock:
                await ws.send(text)
            return True
        except ConnectionClosed:
            return False

    async def _pump(self) -> None:
        """Send the outbox: everything on connect, new messages at once, unacked ones again later."""
        sent_at: dict[str, float] = {}
        resend = self._settings.event_resend_s
        while True:
            self._outbox_changed.clear()
            now = self._clock()
            pending = await self._outbox.pending()
            sent_at = {
                message_id: sent_at[message_id]
                for message_id, _ in pending
                if message_id in sent_at
            }
            for message_id, payload in pending:
                if now - sent_at.get(message_id, -1e18) >= resend:
                    if not await self._send_raw(payload):
                        return
                    sent_at[message_id] = now
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(resend / 2):
                    await self._outbox_changed.wait()
