"""Fixtures for the agent's unit tests: a route over the default world, a fast clock, a flying fake vehicle.

``Flight`` wires a real ``Controller`` and a real ``Outbox`` (SQLite in the
test's temp dir) to the kinematic ``FakeVehicle``, with the clock running
``SPEEDUP`` times faster than real time so a whole delivery takes about a
second. Events land in the outbox exactly as they would be sent to the GCS.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import time
from collections.abc import AsyncIterator, Callable
from pathlib import Path
from typing import Any

import pytest

from drone_agent.config import AgentSettings
from drone_agent.mission.context import MissionContext
from drone_agent.mission.controller import Controller
from drone_agent.mission.vision_landing import VisionLanding
from drone_agent.outbox import Outbox
from skydrop_contracts.enums import AgentState, CommandAction, EventKind
from skydrop_contracts.geo import GeoPoint, LocalProjection
from skydrop_contracts.link import AssignDelivery, Command, CommandResult, Event, ParcelInfo

from .fake_vehicle import FakeVehicle

SPEEDUP = 16.0
HOME = GeoPoint(lat=36.38310, lon=127.36630, alt_amsl=72.0)
ROOF_ALT = 84.0
_PROJ = LocalProjection.at(HOME)


def offset(north_m: float, east_m: float, alt_amsl: float) -> GeoPoint:
    lat, lon = _PROJ.reproject(north_m, east_m)
    return GeoPoint(lat=lat, lon=lon, alt_amsl=alt_amsl)


WAYPOINT = offset(40.0, 30.0, 102.0)
DESTINATION = offset(80.0, 60.0, ROOF_ALT)
ROUTE = [HOME, WAYPOINT, DESTINATION]


def surface(north_m: float, east_m: float) -> float:
    dn, de = _PROJ.project(DESTINATION.lat, DESTINATION.lon)
    return ROOF_ALT if abs(north_m - dn) < 6 and abs(east_m - de) < 6 else HOME.alt_amsl


class FastClock:
    def __init__(self, factor: float = SPEEDUP) -> None:
        self.factor = factor
        self._t0 = time.monotonic()

    def __call__(self) -> float:
        return self._t0 + (time.monotonic() - self._t0) * self.factor


def fast_settings(**overrides: Any) -> AgentSettings:
    data: dict[str, Any] = {
        "flight": {
            "mode_switch_wait_s": 0.2,
            "control_rate_hz": 50.0,
            "arm_retries": 2,
            "arm_retry_s": 0.05,
        },
        "link_loss": {"return_after_s": 30.0},
        "preflight": {"settle_s": 0.2},
    }
    for key, value in overrides.items():
        data.setdefault(key, {}).update(value)
    return AgentSettings.model_validate(data)


def assignment(
    delivery_id: int = 7, points: list[GeoPoint] | None = None, weight_kg: float = 2.0
) -> AssignDelivery:
    return AssignDelivery(
        delivery_id=delivery_id,
        points=points or ROUTE,
        parcel=ParcelInfo(parcel_id=3, tracking_code="SKY-3", weight_kg=weight_kg),
    )


class Flight:
    """A controller flying the fake vehicle; helpers to command it and read its events."""

    def __init__(
        self,
        vehicle: FakeVehicle,
        outbox: Outbox,
        settings: AgentSettings,
        clock: FastClock,
        vision: VisionLanding | None = None,
    ) -> None:
        self.vehicle = vehicle
        self.outbox = outbox
        self.clock = clock
        self.link_down_s: float | None = None
        self.ctx = MissionContext(
            vehicle=vehicle,
            settings=settings,
            gcs_link_down_s=lambda: self.link_down_s,
            take_snapshot=self._snapshot,
            vision=vision,
            clock=clock,
        )
        self.controller = Controller(self.ctx, outbox, self._sink)
        self.snapshots: list[str] = []
        self._task: asyncio.Task[None] | None = None

    async def _snapshot(self, reason: str) -> str | None:
        self.snapshots.append(reason)
        return f"snap-{len(self.snapshots)}"

    async def _sink(
        self,
        kind: EventKind,
        state: AgentState,
        delivery_id: int | None,
        message: str,
        body: dict[str, Any],
    ) -> None:
        await self.outbox.add_event(kind, state, delivery_id, message, body)

    async def start(self) -> None:
        self._task = asyncio.create_task(self.controller.run())

    async def stop(self) -> None:
        if self._task:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task

    async def events(self) -> list[Event]:
        return [
            Event.model_validate_json(p)
            for _, p in await self.outbox.pending(limit=10_000)
            if '"type":"event"' in p
        ]

    async def states(self) -> list[str]:
        return [e.body["to"] for e in await self.events() if e.kind is EventKind.STATE_CHANGED]

    async def kinds(self) -> list[EventKind]:
        return [e.kind for e in await self.events()]

    async def command(
        self, action: CommandAction, command_id: str | None = None, delivery_id: int | None = 7
    ) -> CommandResult:
        cmd = Command(
            command_id=command_id or f"c-{action}-{time.monotonic_ns()}",
            delivery_id=delivery_id,
            action=action,
        )
        async with asyncio.timeout(10):
            result = await self.controller.submit(cmd)
        assert result is not None
        return result

    async def assign(self, message: AssignDelivery | None = None) -> None:
        async with asyncio.timeout(10):
            await self.controller.submit(message or assignment())

    async def wait_state(self, state: AgentState, timeout_s: float = 15.0) -> None:
        """Until the controller is in ``state`` and its transition is recorded (the event
        is written a moment after the state changes)."""
        deadline = time.monotonic() + timeout_s
        while self.controller.state is not state or (await self.states())[-1:] != [state.value]:
            if time.monotonic() > deadline:
                raise AssertionError(
                    f"still {self.controller.state} (wanted {state}); states: {await self.states()}"
                )
            await asyncio.sleep(0.01)

    async def wait_for(
        self, predicate: Callable[[], bool], timeout_s: float = 10.0, what: str = ""
    ) -> None:
        deadline = time.monotonic() + timeout_s
        while not predicate():
            if time.monotonic() > deadline:
                raise AssertionError(f"timed out waiting for {what or predicate}")
            await asyncio.sleep(0.01)

    async def bodies(self, kind: EventKind) -> list[dict[str, Any]]:
        return [json.loads(json.dumps(e.body)) for e in await self.events() if e.kind is kind]


@pytest.fixture
def clock() -> FastClock:
    return FastClock()


@pytest.fixture
async def outbox(tmp_path: Path) -> AsyncIterator[Outbox]:
    box = await Outbox.open(tmp_path / "agent.sqlite3")
    yield box
    await box.close()


@pytest.fixture
async def vehicle(clock: FastClock) -> AsyncIterator[FakeVehicle]:
    v = FakeVehicle(HOME, clock, surface)
    await v.connect()
    yield v
    await v.close()


@pytest.fixture
async def flight(vehicle: FakeVehicle, outbox: Outbox, clock: FastClock) -> AsyncIterator[Flight]:
    f = Flight(vehicle, outbox, fast_settings(), clock)
    await f.start()
    yield f
    await f.stop()
