"""Which vehicles this process holds the link of, and how to reach one held elsewhere.

One live session per vehicle: a new connection replaces the old one, here
or in another GCS process (the newcomer publishes a ``claim`` on the
vehicle's topic; the holder of an older session closes it with 4409).
Requests for a vehicle (send pending commands, take a snapshot) go straight
to a local session, else over the hub to whichever process holds it.
"""

from __future__ import annotations

import asyncio
import contextlib
from typing import Literal

import structlog
from pydantic import BaseModel, ValidationError
from sqlalchemy.exc import SQLAlchemyError

from skydrop_contracts.link import CLOSE_REPLACED

from ..hub import topics
from ..hub.base import Hub, HubError, Subscription
from .session import AgentSession
from .transport import Disconnected

log = structlog.get_logger(__name__)


class LinkControl(BaseModel):
    """A request to the GCS process that holds a vehicle's link (GCS-internal, over the hub)."""

    kind: Literal["claim", "dispatch", "snapshot"]
    #: ``claim``: the session that now holds the link.
    session_id: str | None = None
    #: ``snapshot``: the delivery the picture is for.
    delivery_id: int | None = None


class LinkRegistry:
    def __init__(self, hub: Hub) -> None:
        self._hub = hub
        self._sessions: dict[int, AgentSession] = {}
        self._watchers: dict[str, tuple[Subscription, asyncio.Task[None]]] = {}

    def get(self, vehicle_id: int) -> AgentSession | None:
        return self._sessions.get(vehicle_id)

    def sessions(self) -> list[AgentSession]:
        return list(self._sessions.values())

    async def attach(self, session: AgentSession) -> None:
        """Make ``session`` the vehicle's link, closing any older one (here or elsewhere)."""
        old = self._sessions.get(session.vehicle_id)
        self._sessions[session.vehicle_id] = session
        if old is not None:
            await _replace(old)
        subscription = await self._hub.subscribe([topics.vehicle(session.vehicle_id)])
        task = asyncio.create_task(
            self._watch(session, subscription), name=f"link-control-{session.vehicle_id}"
        )
        self._watchers[session.id] = (subscription, task)
        await self._publish(session.vehicle_id, LinkControl(kind="claim", session_id=session.id))

    async def detach(self, session: AgentSession) -> None:
        if self._sessions.get(session.vehicle_id) is session:
            del self._sessions[session.vehicle_id]
        watcher = self._watchers.pop(session.id, None)
        if watcher is not None:
            subscription, task = watcher
            if task is not asyncio.current_task():
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await task
            await subscription.aclose()

    async def route(self, vehicle_id: int, control: LinkControl) -> None:
        """Carry out ``control`` for the vehicle: here if this process holds it, else over the hub."""
        session = self._sessions.get(vehicle_id)
        if session is None or session.closing:
            await self._publish(vehicle_id, control)
        else:
            await _carry_out(session, control)

    async def _publish(self, vehicle_id: int, control: LinkControl) -> None:
        try:
            await self._hub.publish(topics.vehicle(vehicle_id), control.model_dump_json())
        except HubError as exc:
            # Pending commands are also picked up by the sweeper; a lost claim only
            # delays closing a stale session (the old socket dies on its own).
            log.warning(
                "link_control_not_published",
                vehicle_id=vehicle_id,
                kind=control.kind,
                error=str(exc),
            )

    async def _watch(self, session: AgentSession, subscription: Subscription) -> None:
        async for message in subscription:
            try:
                control = LinkControl.model_validate_json(message.payload)
            except ValidationError:
                log.error("link_control_malformed", payload=message.payload[:200])
                continue
            if control.kind == "claim":
                if control.session_id != session.id:
                    # Another process holds the link now: route nothing more to this one.
                    if self._sessions.get(session.vehicle_id) is session:
                        del self._sessions[session.vehicle_id]
                    await _replace(session)
                    return
                continue
            await _carry_out(session, control)


async def _replace(session: AgentSession) -> None:
    session.replaced = True
    await session.close(CLOSE_REPLACED, "replaced by a newer connection of this vehicle")


async def _carry_out(session: AgentSession, control: LinkControl) -> None:
    try:
        if control.kind == "dispatch":
            await session.send_pending()
        elif control.kind == "snapshot":
            await session.request_snapshot(control.delivery_id)
    except Disconnected:
        pass  # the sweeper sends pending commands on the next connection
    except SQLAlchemyError:
        log.exception("link_control_failed", vehicle_id=session.vehicle_id, kind=control.kind)
