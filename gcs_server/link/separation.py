"""The tactical separation check of the vehicles in flight, on every telemetry message.

Each session hands its vehicle's telemetry to ``SeparationMonitor.observe``,
which updates the ``SeparationWatch`` (``airspace/separation.py``) at once: a
grid lookup, no I/O on the telemetry path. The changes it reports are carried
out in order by one background task:

* separation lost: a ``separation`` event on both deliveries, published live
  (the browsers' alarm), and a ``hold`` by the system for the delivery that
  gives way (lower parcel priority, then the later start); once per loss, never
  again while it lasts, so an operator who resumes it meanwhile is not overruled;
* separation regained: a ``separation`` event on both. Nothing resumes on its
  own: the operator does, after looking (docs/operator-guide.md).

Several GCS processes: each also follows the other processes' vehicles over the
hub's live topic (their telemetry as published to browsers), so every process
knows every vehicle in flight. A pair is acted on by the process that holds the
link of the vehicle that gives way (the others see the same pair and stay
quiet), so it is recorded and held once; while no process holds that link (it
could not be told to hold either) the encounter is not recorded, and the link-loss
alarm is what the operator sees. A vehicle not heard from for
``SKYDROP_TELEMETRY_OFFLINE_S`` leaves the watch, ending its conflicts.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from typing import TYPE_CHECKING

import structlog
from pydantic import ValidationError
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from skydrop_contracts.link import Telemetry, utc_now
from skydrop_contracts.live import LiveTelemetry

from ..airspace.separation import Change, Minima, SeparationWatch, fix_of, yielding
from ..config import Settings
from ..hub import topics
from ..hub.base import Hub, Subscription
from ..hub.live import TELEMETRY, unpack
from ..services import separation
from ..services.dispatch import CommandDispatcher
from .publish import LivePublisher

if TYPE_CHECKING:
    from .registry import LinkRegistry  # which imports the sessions, which import this

log = structlog.get_logger(__name__)

#: Silent vehicles are looked for at most this often, s.
_FORGET_EVERY_S = 1.0
#: Why a vehicle's conflicts end when it is no longer in flight.
LEFT_FLIGHT = "no longer in flight"


def minima_of(settings: Settings) -> Minima:
    return Minima(
        horizontal_m=settings.separation_horizontal_m,
        vertical_m=settings.separation_vertical_m,
        hysteresis_m=settings.separation_hysteresis_m,
    )


class SeparationMonitor:
    def __init__(
        self,
        settings: Settings,
        sessions: async_sessionmaker[AsyncSession],
        registry: LinkRegistry,
        publisher: LivePublisher,
        dispatcher: CommandDispatcher,
        hub: Hub,
    ) -> None:
        self.watch = SeparationWatch(minima_of(settings))
        self._forget_after_s = settings.telemetry_offline_s
        self._sessions = sessions
        self._registry = registry
        self._publisher = publisher
        self._dispatcher = dispatcher
        self._hub = hub
        self._changes: asyncio.Queue[Change] = asyncio.Queue()
        #: The conflicts this process recorded, as (first, second vehicle id).
        self._recorded: set[tuple[int, int]] = set()
        self._forgot_s = 0.0
        self._subscription: Subscription | None = None
        self._tasks: list[asyncio.Task[None]] = []

    async def start(self) -> None:
        self._subscription = await self._hub.subscribe([topics.LIVE], maxsize=50_000)
        self._tasks = [
            asyncio.create_task(self._act_in_order(), name="separation-actions"),
            asyncio.create_task(self._follow(self._subscription), name="separation-follow"),
        ]

    async def aclose(self) -> None:
        for task in self._tasks:
            task.cancel()
        for task in self._tasks:
            with contextlib.suppress(asyncio.CancelledError):
                await task
        if self._subscription is not None:
            await self._subscription.aclose()

    def observe(self, vehicle_id: int, telemetry: Telemetry, under_way: bool) -> None:
        """The vehicle's latest telemetry; ``under_way``: its delivery is under way (starting,
        in flight or returning) as the GCS stores it."""
        now_s = time.monotonic()
        fix = fix_of(vehicle_id, telemetry, now_s) if under_way else None
        if fix is None:
            changes = self.watch.leave(vehicle_id, LEFT_FLIGHT)
        else:
            changes = self.watch.update(fix)
        if now_s - self._forgot_s >= _FORGET_EVERY_S:
            self._forgot_s = now_s
            changes += self.watch.forget_before(
                now_s - self._forget_after_s, f"not heard from for {self._forget_after_s:.0f} s"
            )
        for change in changes:
            self._changes.put_nowait(change)

    async def settled(self) -> None:
        """Wait until every change observed so far is carried out (tests)."""
        await self._changes.join()

    # ------------------------------------------------------------------ other processes' vehicles

    async def _follow(self, subscription: Subscription) -> None:
        async for message in subscription:
            try:
                items = unpack(message.payload)
            except ValueError:
                continue
            for item in items:
                vid = item.vehicle_id
                if item.kind != TELEMETRY or vid is None or self._registry.get(vid) is not None:
                    continue  # this process's own vehicles are observed by their sessions
                try:
                    telemetry = LiveTelemetry.model_validate_json(item.text).telemetry
                except ValidationError:
                    continue
                self.observe(vid, telemetry, under_way=True)

    # ------------------------------------------------------------------ carrying out

    async def _act_in_order(self) -> None:
        while True:
            change = await self._changes.get()
            try:
                if change.lost:
                    await self._lost(change)
                else:
                    await self._regained(change)
            except Exception:
                log.exception(
                    "separation_action_failed",
                    lost=change.lost,
                    vehicle_ids=[change.first.vehicle_id, change.second.vehicle_id],
                )
            finally:
                self._changes.task_done()

    async def _lost(self, change: Change) -> None:
        pair = (change.first.vehicle_id, change.second.vehicle_id)
        async with self._sessions() as session:
            found = await separation.deliveries_of(session, change)
            if found is None:
                return
            first, second = found
            ranked = yielding(separation.rank_of(first), separation.rank_of(second))
            gives_way, other = (
                (first, second) if ranked.delivery_id == first.id else (second, first)
            )
            if self._registry.get(gives_way.vehicle_id) is None:
                return  # the process that holds its link records and holds it
            rows = await separation.record_loss(
                session, change, first, second, gives_way, self.watch.minima, utc_now()
            )
            self._recorded.add(pair)
            log.warning(
                "separation_lost",
                vehicle_ids=list(pair),
                delivery_ids=[first.id, second.id],
                horizontal_m=round(change.spacing.horizontal_m, 1) if change.spacing else None,
                vertical_m=round(change.spacing.vertical_m, 1) if change.spacing else None,
                gives_way=gives_way.id,
            )
            for row in rows:
                await self._publisher.event(row)
            command = await separation.hold(session, self._dispatcher, gives_way, other)
        if command is not None:
            log.warning(
                "separation_hold",
                delivery_id=gives_way.id,
                command_id=str(command.command_id),
            )

    async def _regained(self, change: Change) -> None:
        pair = (change.first.vehicle_id, change.second.vehicle_id)
        if pair not in self._recorded:
            return  # recorded by another process, or not at all
        self._recorded.discard(pair)
        async with self._sessions() as session:
            found = await separation.deliveries_of(session, change)
            if found is None:
                return
            rows = await separation.record_regained(session, change, *found, utc_now())
        log.info("separation_regained", vehicle_ids=list(pair), why=change.why or None)
        for row in rows:
            await self._publisher.event(row)
