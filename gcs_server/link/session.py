"""One connected agent: the frames it sends, the commands and assignments it is sent.

Every frame goes through ``parse_agent_message``. A malformed or oversized
frame, or one the GCS cannot store, is answered with ``error`` (naming the
frame's id when it has one), logged, and the session goes on: an agent never
brings the GCS down.

Acks: an event, command result or snapshot is acked once it is stored (or was
stored before: resends are idempotent), and also when it is refused for good
on its meaning (not its form). A frame that does not parse, or that the
database failed to take, is not acked: the agent resends it, and a GCS that
understands it (or has its database back) stores it then.
"""

from __future__ import annotations

import asyncio
import time
import uuid
from dataclasses import dataclass
from datetime import datetime

import structlog
from pydantic import BaseModel, ValidationError
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from skydrop_contracts.enums import AgentState, CommandAction, DeliveryStatus, VehicleStatus
from skydrop_contracts.link import (
    MAX_MESSAGE_BYTES,
    AgentAck,
    Command,
    CommandResult,
    Event,
    GcsAck,
    Hello,
    LinkError,
    RequestSnapshot,
    Snapshot,
    Telemetry,
    UpdateFence,
    encode,
    parse_agent_message,
    utc_now,
)
from skydrop_contracts.live import LinkHealth, LivePresence

from ..config import Settings
from ..errors import DomainError
from ..models import Delivery
from ..services import agent_commands, agent_events, airspace, fence_updates
from ..services.deliveries import UNDER_WAY
from ..services.telemetry import TrackRecorder
from .messages import assignment_of, describe_error, frame_id
from .publish import LivePublisher
from .separation import SeparationMonitor
from .stats import LinkStats
from .transport import AgentSocket, Disconnected, ErrorCode

log = structlog.get_logger(__name__)


@dataclass(frozen=True, slots=True)
class LinkParts:
    """What every session of this process shares."""

    settings: Settings
    sessions: async_sessionmaker[AsyncSession]
    publisher: LivePublisher
    recorder: TrackRecorder
    separation: SeparationMonitor


class AgentSession:
    def __init__(
        self, parts: LinkParts, socket: AgentSocket, vehicle_id: int, token_hash: str, hello: Hello
    ) -> None:
        self.id = uuid.uuid4().hex
        self.vehicle_id = vehicle_id
        self.token_hash = token_hash
        self.agent_version = hello.agent_version
        self.agent_state: AgentState = hello.state
        self.delivery_id = hello.delivery_id
        self.connected_at = utc_now()
        self.status = VehicleStatus.ONLINE
        self.replaced = False
        self.presence_published_s = 0.0
        self.last_heard_s = time.monotonic()
        self.last_seen_at: datetime = self.connected_at
        self.latest: Telemetry | None = None
        self.stats = LinkStats()
        self._parts = parts
        self._socket = socket
        self._log = log.bind(vehicle_id=vehicle_id, session=self.id[:8])
        self._hello = hello
        self._sent_commands: set[uuid.UUID] = set()
        self._assigned: set[int] = set()
        #: (delivery id, fence revision) sent over this connection.
        self._sent_fences: set[tuple[int, int]] = set()
        self._deliveries: dict[int, DeliveryStatus | None] = {}
        self._send_lock = asyncio.Lock()
        self._dispatch_lock = asyncio.Lock()
        self._closed = False

    # ------------------------------------------------------------------ sending

    async def send(self, message: BaseModel) -> None:
        async with self._send_lock:
            await self._socket.send(encode(message))

    @property
    def closing(self) -> bool:
        return self._closed

    async def close(self, code: int, reason: str) -> None:
        if not self._closed:
            self._closed = True
            self._log.info("agent_session_closing", code=code, reason=reason)
            await self._socket.close(code, reason)

    async def refuse(self, code: ErrorCode, message: str, ref_id: str | None = None) -> None:
        self._log.warning("agent_frame_refused", code=code, message=message, ref_id=ref_id)
        try:
            await self.send(LinkError(code=code, message=message[:1000], ref_id=ref_id))
        except Disconnected:
            pass

    async def send_pending(self) -> None:
        """Send this vehicle's pending commands not yet sent over this connection, oldest first,
        then the fences zone writes changed (``services.fence_updates``) not yet sent over it.

        A ``start`` goes after the delivery's ``assign_delivery`` unless the
        agent already holds that delivery ready. Commands pending from an
        earlier connection are sent again: the agent answers an id it applied
        from its own record instead of applying it twice; a fence it already
        holds it keeps without uploading it again.
        """
        async with self._dispatch_lock, self._parts.sessions() as session:
            for command in await agent_commands.pending_commands(session, [self.vehicle_id]):
                if command.command_id in self._sent_commands:
                    continue
                if command.action is CommandAction.START and not self._holds_ready(
                    command.delivery_id
                ):
                    delivery = await session.get(Delivery, command.delivery_id)
                    if delivery is None:
                        continue
                    fence = await airspace.delivery_fence(session, self._parts.settings, delivery)
                    await fence_updates.record_assigned(session, delivery, fence)
                    await self.send(assignment_of(delivery, fence))
                    self._assigned.add(delivery.id)
                    self._sent_fences.add((delivery.id, delivery.fence_revision))
                await self.send(
                    Command(
                        command_id=str(command.command_id),
                        delivery_id=command.delivery_id,
                        action=command.action,
                    )
                )
                self._sent_commands.add(command.command_id)
                self._log.info(
                    "command_sent",
                    command_id=str(command.command_id),
                    action=command.action.value,
                    resent=str(command.command_id) in self._hello.applied_command_ids,
                )
            for delivery in await fence_updates.outstanding(session, self.vehicle_id):
                key = (delivery.id, delivery.fence_revision)
                if key in self._sent_fences:
                    continue
                fence = fence_updates.fence_of(delivery)
                await self.send(
                    UpdateFence(
                        delivery_id=delivery.id, fence=fence, revision=delivery.fence_revision
                    )
                )
                self._sent_fences.add(key)
                self._log.info("fence_sent", delivery_id=delivery.id,
                               revision=delivery.fence_revision, zones=len(fence))  # fmt: skip

    async def request_snapshot(self, delivery_id: int | None) -> None:
        await self.send(RequestSnapshot(delivery_id=delivery_id))

    def _holds_ready(self, delivery_id: int) -> bool:
        if delivery_id in self._assigned:
            return True
        return self._hello.delivery_id == delivery_id and self._hello.state is AgentState.READY

    # ------------------------------------------------------------------ receiving

    async def run(self) -> None:
        """Handle frames until the agent disconnects."""
        while True:
            raw = await self._socket.receive()
            if isinstance(raw, bytes):
                try:
                    raw = raw.decode()
                except UnicodeDecodeError:
                    await self.refuse("bad_message", "binary frame is not UTF-8 JSON")
                    continue
            await self.handle(raw)

    async def handle(self, raw: str) -> None:
        size = len(raw.encode())
        if size > MAX_MESSAGE_BYTES:
            await self.refuse("too_large", f"frame of {size} bytes exceeds {MAX_MESSAGE_BYTES}")
            return
        try:
            message = parse_agent_message(raw)
        except (ValidationError, ValueError) as exc:
            await self.refuse("bad_message", describe_error(exc), frame_id(raw))
            return
        try:
            match message:
                case Telemetry():
                    await self._on_telemetry(message, raw)
                case Event():
                    await self._on_event(message)
                case CommandResult():
                    await self._on_command_result(message)
                case Snapshot():
                    await self._on_snapshot(message)
                case AgentAck():
                    pass  # the GCS keeps nothing waiting for agent acks
                case Hello():
                    await self.refuse(
                        "bad_message", "hello was already received on this connection", message.id
                    )
        except Disconnected:
            raise
        except DomainError as exc:
            # Refused for good (an image that is no JPEG, a command that is not this
            # vehicle's): acked so the agent stops resending it.
            await self.refuse("bad_message", exc.message, message.id)
            await self.send(GcsAck(ref_id=message.id))
        except Exception:
            # The GCS's fault (its database is away, a bug), not the agent's: the link stays
            # up and the unacked message comes again.
            self._log.exception("agent_frame_failed", type=message.type, id=message.id)
            await self.refuse(
                "internal", "the GCS could not handle this message; send it again", message.id
            )

    async def _on_telemetry(self, telemetry: Telemetry, raw: str) -> None:
        delivery_id = telemetry.delivery_id
        if delivery_id is not None and delivery_id not in self._deliveries:
            await self._load_delivery(delivery_id)
        if delivery_id is not None and self._deliveries[delivery_id] is None:
            await self.refuse(
                "bad_message", f"delivery {delivery_id} is not this vehicle's", telemetry.id
            )
            return
        now_s = time.monotonic()
        received_at = utc_now()
        self.stats.add(now_s, telemetry.seq, (received_at - telemetry.ts).total_seconds() * 1000.0)
        self.last_heard_s = now_s
        self.last_seen_at = received_at
        self.latest = telemetry
        self.agent_state = telemetry.state
        self.delivery_id = telemetry.delivery_id
        await self._parts.publisher.telemetry(self.vehicle_id, received_at, raw)
        under_way = delivery_id is not None and self._deliveries[delivery_id] in UNDER_WAY
        self._parts.separation.observe(self.vehicle_id, telemetry, under_way)
        if delivery_id is not None and under_way:
            self._parts.recorder.offer(self.vehicle_id, delivery_id, telemetry, now_s)

    async def _on_event(self, event: Event) -> None:
        async with self._parts.sessions() as session:
            recorded = await agent_events.record_event(session, self.vehicle_id, event, utc_now())
        await self.send(GcsAck(ref_id=event.id))
        self.agent_state = event.state
        if recorded is None:
            return  # a resend of a stored event: acked again, nothing else
        publisher = self._parts.publisher
        await publisher.event(recorded.event)
        delivery = recorded.delivery
        if delivery is not None:
            self._deliveries[delivery.id] = delivery.status
            self._parts.recorder.at_event(self.vehicle_id, delivery.id, time.monotonic())
            if recorded.status_changed:
                await publisher.delivery(delivery)
                self._log.info(
                    "delivery_progress",
                    delivery_id=delivery.id,
                    status=delivery.status.value,
                    parcel_status=delivery.parcel.status.value,
                    agent_state=event.state.value,
                )

    async def _on_command_result(self, result: CommandResult) -> None:
        async with self._parts.sessions() as session:
            closed = await agent_commands.close_with_result(
                session, self.vehicle_id, result, utc_now(), self._parts.settings.command_timeout_s
            )
        await self.send(GcsAck(ref_id=result.id))
        self.agent_state = result.state
        if closed is not None:
            await self._parts.publisher.command(closed.command)
            if closed.replanned is not None:
                await self._parts.publisher.delivery(closed.replanned)

    async def _on_snapshot(self, snapshot: Snapshot) -> None:
        async with self._parts.sessions() as session:
            row = await agent_events.record_snapshot(session, self.vehicle_id, snapshot, utc_now())
        await self.send(GcsAck(ref_id=snapshot.id))
        if row is not None:
            await self._parts.publisher.snapshot(row)

    async def _load_delivery(self, delivery_id: int) -> None:
        """Cache the status of a delivery named by telemetry (None: not this vehicle's)."""
        async with self._parts.sessions() as session:
            delivery = await agent_events.own_delivery(session, self.vehicle_id, delivery_id)
        self._deliveries[delivery_id] = delivery.status if delivery else None

    # ------------------------------------------------------------------ presence

    def presence(self, now_s: float) -> LivePresence:
        figures = self.stats.figures(now_s)
        latest = self.latest
        return LivePresence(
            vehicle_id=self.vehicle_id,
            status=self.status,
            last_seen_at=self.last_seen_at,
            agent_state=self.agent_state,
            delivery_id=self.delivery_id,
            link=LinkHealth(
                connected=True,
                connected_since=self.connected_at,
                autopilot_connected=latest.autopilot_connected if latest else None,
                latency_ms=latest.gcs_link_latency_ms if latest else None,
                transit_ms=figures.transit_ms,
                loss_pct=figures.loss_pct,
                rate_hz=figures.rate_hz,
                window_s=self.stats.window_s,
                outbox_pending=latest.outbox_pending if latest else None,
            ),
        )
