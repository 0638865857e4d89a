"""The agent link as one part of the GCS runtime: built, started and closed together.

``open_link`` picks the hub (Redis when ``SKYDROP_REDIS_URL`` is set, else
in-process) and runs the background work: track flushing, the monitor and the
tactical separation check.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

import structlog
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from ..config import Settings
from ..hub.base import Hub
from ..hub.inprocess import InProcessHub
from ..hub.live import LiveFanout
from ..hub.redis import RedisHub
from ..services.telemetry import TrackRecorder
from .dispatcher import LinkDispatcher
from .monitor import LinkMonitor
from .publish import LivePublisher
from .registry import LinkRegistry
from .separation import SeparationMonitor
from .session import LinkParts

log = structlog.get_logger(__name__)

#: Close code for agents when the GCS shuts down (WebSocket "going away").
CLOSE_GOING_AWAY = 1001


def hub_for(settings: Settings) -> Hub:
    if settings.redis_url:
        return RedisHub(settings.redis_url, prefix=settings.redis_prefix)
    return InProcessHub()


class AgentLink:
    def __init__(
        self, settings: Settings, sessions: async_sessionmaker[AsyncSession], hub: Hub
    ) -> None:
        self.hub = hub
        publisher = self.publisher = LivePublisher(hub, 1.0 / settings.live_frame_hz)
        recorder = TrackRecorder(sessions)
        self.registry = LinkRegistry(hub)
        self.dispatcher = LinkDispatcher(sessions, self.registry, publisher)
        self.separation = SeparationMonitor(
            settings, sessions, self.registry, publisher, self.dispatcher, hub
        )
        self.parts = LinkParts(settings, sessions, publisher, recorder, self.separation)
        self.monitor = LinkMonitor(settings, sessions, self.registry, publisher)
        self.fanout = LiveFanout(hub)
        self._tasks: list[asyncio.Task[None]] = []

    async def start(self) -> None:
        await self.hub.start()
        await self.fanout.start()
        await self.publisher.batcher.start()
        await self.separation.start()
        self._tasks = [
            asyncio.create_task(self.parts.recorder.run(), name="track-recorder"),
            asyncio.create_task(self.monitor.run(), name="link-monitor"),
        ]

    async def aclose(self) -> None:
        for session in self.registry.sessions():
            await session.close(CLOSE_GOING_AWAY, "the GCS is shutting down")
        for task in self._tasks:
            task.cancel()
        for task in self._tasks:
            with contextlib.suppress(asyncio.CancelledError):
                await task
        await self.separation.aclose()
        await self.parts.recorder.flush()
        await self.publisher.batcher.aclose()
        await self.fanout.aclose()
        await self.hub.aclose()


@asynccontextmanager
async def open_link(
    settings: Settings, sessions: async_sessionmaker[AsyncSession]
) -> AsyncIterator[AgentLink]:
    link = AgentLink(settings, sessions, hub_for(settings))
    await link.start()
    log.info("agent_link_started", hub=type(link.hub).__name__)
    try:
        yield link
    finally:
        await link.aclose()
