"""The agent link's ``CommandDispatcher``: commands recorded by the REST API reach the vehicle.

A command is published live as pending and handed to whichever GCS process
holds the vehicle's link (this one or another, over the hub); that process's
session sends it (a ``start`` after its ``assign_delivery``). If nothing
holds the link, ``start`` fails at once ("vehicle … is offline") and the
delivery is planned again; any other command stays pending, is sent if the
agent reconnects within the command timeout, and times out otherwise. A fence
changed by a zone write goes the same way: its alarm is published live, and
the process holding the link sends the new fence (``AgentSession.send_pending``),
or the next connection of the vehicle does.
"""

from __future__ import annotations

import structlog
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker
from sqlalchemy.orm.attributes import set_committed_value

from skydrop_contracts.enums import CommandAction, VehicleStatus

from ..models import CommandRecord, Delivery
from ..services import agent_commands
from ..services.dispatch import FenceChange
from .publish import LivePublisher
from .registry import LinkControl, LinkRegistry

log = structlog.get_logger(__name__)


class LinkDispatcher:
    def __init__(
        self,
        sessions: async_sessionmaker[AsyncSession],
        registry: LinkRegistry,
        publisher: LivePublisher,
    ) -> None:
        self._sessions = sessions
        self._registry = registry
        self._publisher = publisher

    async def dispatch(self, command: CommandRecord, delivery: Delivery) -> None:
        await self._publisher.command(command)
        if command.action is CommandAction.START:
            await self._publisher.delivery(delivery)
            if (
                self._registry.get(delivery.vehicle_id) is None
                and delivery.vehicle.status is VehicleStatus.OFFLINE
            ):
                await self._fail_offline(command, delivery)
                return
        await self._registry.route(delivery.vehicle_id, LinkControl(kind="dispatch"))

    async def fences_changed(self, changes: list[FenceChange]) -> None:
        for change in changes:
            if change.alarm is not None:
                await self._publisher.event(change.alarm)
            if change.fence_changed:
                await self._registry.route(change.delivery.vehicle_id, LinkControl(kind="dispatch"))

    async def _fail_offline(self, command: CommandRecord, delivery: Delivery) -> None:
        message = f"vehicle {delivery.vehicle.name!r} is offline: its agent is not connected"
        async with self._sessions() as session:
            closed = await agent_commands.close_unsent(session, command.id, message)
        if closed is None:
            return
        log.info(
            "command_failed_offline",
            command_id=str(command.command_id),
            vehicle_id=delivery.vehicle_id,
        )
        # The caller answers the request with its own copies: show them what was stored.
        for key in ("status", "answered_at", "result_message"):
            set_committed_value(command, key, getattr(closed.command, key))
        await self._publisher.command(closed.command)
        if closed.replanned is not None:
            for key in ("status", "started_at", "started_by_id"):
                set_committed_value(delivery, key, getattr(closed.replanned, key))
            await self._publisher.delivery(closed.replanned)
