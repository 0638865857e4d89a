"""The link's clock: presence, command timeouts, and the safety net for undelivered commands.

Every tick (a fraction of the stale time) the monitor of each GCS process

* sets the status of the vehicles it holds from their silence (online →
  stale → offline) and publishes a ``presence`` message on every change and
  about once a second with link health;
* writes their status and last-seen time to the database every few seconds,
  and ends any link whose token was rotated or whose vehicle was disabled;
* marks offline the vehicles that no process has seen for the offline time;
* times out pending commands and sends the pending commands a local session
  has not sent (a hub message lost on the way).
"""

from __future__ import annotations

import asyncio
import time
from datetime import datetime

import structlog
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from skydrop_contracts.enums import VehicleStatus
from skydrop_contracts.link import CLOSE_FORBIDDEN, CLOSE_UNAUTHORIZED
from skydrop_contracts.live import LinkHealth, LivePresence

from ..config import Settings
from ..services import agent_commands, presence
from .presence import presence_status
from .publish import LivePublisher
from .registry import LinkControl, LinkRegistry
from .session import AgentSession
from .stats import WINDOW_S

log = structlog.get_logger(__name__)

PRESENCE_EVERY_S = 1.0
SWEEP_EVERY_S = 1.0


def stored_presence(
    vehicle_id: int, last_seen_at: datetime | None, status: VehicleStatus = VehicleStatus.OFFLINE
) -> LivePresence:
    """Presence known only from the database (no link figures)."""
    return LivePresence(
        vehicle_id=vehicle_id,
        status=status,
        last_seen_at=last_seen_at,
        link=LinkHealth(connected=status is not VehicleStatus.OFFLINE, window_s=WINDOW_S),
    )


class LinkMonitor:
    def __init__(
        self,
        settings: Settings,
        sessions: async_sessionmaker[AsyncSession],
        registry: LinkRegistry,
        publisher: LivePublisher,
    ) -> None:
        self._settings = settings
        self._sessions = sessions
        self._registry = registry
        self._publisher = publisher
        self.tick_s = min(0.5, settings.telemetry_stale_s / 4)
        # Often enough that a live holder always looks alive to the other processes' sweeps.
        self.write_every_s = min(3.0, settings.telemetry_offline_s / 3)
        self._written_s = 0.0
        self._swept_s = 0.0

    async def run(self) -> None:
        while True:
            await asyncio.sleep(self.tick_s)
            try:
                await self.tick(time.monotonic())
            except SQLAlchemyError:
                log.exception("link_monitor_tick_failed")

    async def tick(self, now_s: float) -> None:
        changed = self._update_statuses(now_s)
        # Stored before it is announced: a browser that hears "offline" reads offline too.
        if changed or now_s - self._written_s >= self.write_every_s:
            self._written_s = now_s
            await self._write_and_check()
        await self._publish_presence(now_s, changed)
        if now_s - self._swept_s >= SWEEP_EVERY_S:
            self._swept_s = now_s
            await self._sweep()

    async def disconnected(self, session: AgentSession) -> None:
        """The session ended; unless a newer connection took over, the vehicle is offline."""
        if session.replaced or self._registry.get(session.vehicle_id) is not None:
            return
        async with self._sessions() as db:
            await presence.mark_offline(db, session.vehicle_id)
        await self._publisher.presence(stored_presence(session.vehicle_id, session.last_seen_at))

    def _update_statuses(self, now_s: float) -> set[str]:
        """Set each held vehicle's status from its silence; returns the sessions that changed."""
        settings = self._settings
        changed: set[str] = set()
        for session in self._registry.sessions():
            status = presence_status(
                True,
                now_s - session.last_heard_s,
                settings.telemetry_stale_s,
                settings.telemetry_offline_s,
            )
            if status is not session.status:
                log.info("vehicle_presence", vehicle_id=session.vehicle_id, status=status.value,
                         was=session.status.value)  # fmt: skip
                session.status = status
                changed.add(session.id)
        return changed

    async def _publish_presence(self, now_s: float, changed: set[str]) -> None:
        for session in self._registry.sessions():
            if session.id in changed or now_s - session.presence_published_s >= PRESENCE_EVERY_S:
                session.presence_published_s = now_s
                await self._publisher.presence(session.presence(now_s))

    async def _write_and_check(self) -> None:
        held = self._registry.sessions()
        if not held:
            return
        async with self._sessions() as db:
            await presence.mark_seen(
                db,
                [
                    presence.Seen(
                        s.vehicle_id,
                        s.status,
                        s.last_seen_at,
                        s.latest.battery_pct if s.latest is not None else None,
                    )
                    for s in held
                ],
            )
            now = await presence.credentials(db, [s.vehicle_id for s in held])
        for session in held:
            found = now.get(session.vehicle_id)
            if found is None or found.token_hash != session.token_hash:
                await session.close(
                    CLOSE_UNAUTHORIZED, "the vehicle token was rotated or the vehicle deleted"
                )
            elif found.disabled:
                await session.close(CLOSE_FORBIDDEN, "the vehicle was disabled")

    async def _sweep(self) -> None:
        held = {s.vehicle_id for s in self._registry.sessions()}
        async with self._sessions() as db:
            silent = await presence.sweep_silent(
                db, self._settings.telemetry_offline_s + self.write_every_s, held
            )
            closed = await agent_commands.time_out_commands(db, self._settings.command_timeout_s)
            pending_here = {c.vehicle_id for c in await agent_commands.pending_commands(db, held)}
        for vehicle_id, last_seen_at in silent:
            log.info(
                "vehicle_presence",
                vehicle_id=vehicle_id,
                status="offline",
                reason="not seen by any GCS",
            )
            await self._publisher.presence(stored_presence(vehicle_id, last_seen_at))
        for command in closed:
            log.warning("command_timed_out", command_id=str(command.command.command_id),
                        action=command.command.action.value, vehicle_id=command.command.vehicle_id)  # fmt: skip
            await self._publisher.command(command.command)
            if command.replanned is not None:
                await self._publisher.delivery(command.replanned)
        for vehicle_id in pending_here:
            await self._registry.route(vehicle_id, LinkControl(kind="dispatch"))
