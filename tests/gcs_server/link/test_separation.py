"""The tactical separation check through the GCS: two scripted agents fly toward each other.

Both deliveries get the ``separation`` alarm, the lower-priority one is told to hold
exactly once (not again while the conflict lasts, even after an operator resumes it),
and both get the event when the vehicles are apart again. The strategic check at start
is switched off here, so both can start on the same route.
"""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from gcs_server.config import Settings
from gcs_server.hub import topics
from gcs_server.hub.live import Item, pack
from skydrop_contracts.enums import AgentState, CommandAction, EventKind
from skydrop_contracts.geo import LocalProjection
from skydrop_contracts.link import (
    AssignDelivery,
    Command,
    CommandResult,
    GcsAck,
    Telemetry,
    utc_now,
)
from skydrop_contracts.live import LiveTelemetry
from tests.conftest import settings_for
from tests.support.gcs import Gcs
from tests.support.gcs_client import HOME, expect
from tests.support.narrow import known

from .conftest import require_redis, token_for
from .peers import TIMEOUT_S, Browser, FakeAgent
from .test_commands import eventually, issue
from .test_live import bearer

FRAME = LocalProjection(HOME["lat"], HOME["lon"], HOME["alt_amsl"])
#: Link timers at their defaults' scale, and no strategic deconfliction.
SETTINGS: dict[str, Any] = {
    "command_timeout_s": 10.0,
    "telemetry_stale_s": 2.0,
    "telemetry_offline_s": 10.0,
    "deconfliction_horizontal_m": 0.0,
    "deconfliction_vertical_m": 0.0,
    "deconfliction_time_margin_s": 0.0,
}


@pytest.fixture
def gcs_settings(database_url: str, tmp_path: Path) -> Settings:
    return settings_for(database_url, tmp_path, **SETTINGS)


@dataclass
class Flyer:
    """A scripted vehicle on a straight east-west line, ``east_step_m`` a step."""

    agent: FakeAgent
    delivery_id: int
    vehicle_id: int
    north_m: float
    east_m: float
    east_step_m: float
    state: AgentState = AgentState.ENROUTE
    moving: bool = True

    async def step(self) -> None:
        if self.moving:
            self.east_m += self.east_step_m
        lat, lon = FRAME.reproject(self.north_m, self.east_m)
        await self.agent.send(
            self.agent.telemetry(
                delivery_id=self.delivery_id, state=self.state, lat_deg=lat, lon_deg=lon,
                alt_amsl_m=102.0, in_air=True,
            )
        )  # fmt: skip

    def commands(self, action: CommandAction) -> list[Command]:
        return [c for c in self.agent.received(Command) if c.action is action]


async def launch(
    gcs: Gcs, base_url: str, priority: int, north_m: float, east_m: float, east_step_m: float
) -> Flyer:
    """A vehicle whose delivery of a parcel of ``priority`` was started (start acked)."""
    vehicle_id, token = await token_for(gcs)
    parcel = await gcs.create_parcel(priority=priority)
    delivery = await gcs.create_delivery(vehicle_id=vehicle_id, parcel_id=parcel["id"])
    agent = await FakeAgent.connect(base_url, token)
    expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    await agent.expect(AssignDelivery)
    start = await agent.inbox.take(
        lambda m: isinstance(m, Command) and m.action is CommandAction.START
    )
    await agent.send(CommandResult(command_id=start.command_id, ok=True, state=AgentState.READY))
    return Flyer(agent, delivery["id"], vehicle_id, north_m, east_m, east_step_m)


async def step_all(flyers: list[Flyer]) -> None:
    """One step of every flyer: telemetry at about 20 Hz."""
    for flyer in flyers:
        await flyer.step()
    await asyncio.sleep(0.05)


async def fly_until(flyers: list[Flyer], done: Callable[[], bool]) -> None:
    async with asyncio.timeout(TIMEOUT_S):
        while not done():
            await step_all(flyers)


async def keep_flying(flyers: list[Flyer], steps: int) -> None:
    for _ in range(steps):
        await step_all(flyers)


async def answer(flyer: Flyer, command: Command, state: AgentState) -> None:
    """What an agent does: the result, and the state change as an event."""
    flyer.state = state
    result = CommandResult(command_id=command.command_id, ok=True, state=state)
    await flyer.agent.send(result)
    await flyer.agent.expect(GcsAck, lambda ack: ack.ref_id == result.id)
    event = flyer.agent.event(EventKind.STATE_CHANGED, state, flyer.delivery_id)
    await flyer.agent.send(event)
    await flyer.agent.expect(GcsAck, lambda ack: ack.ref_id == event.id)


def separation_events(browser: Browser, lost: bool) -> list[dict[str, Any]]:
    return [
        e
        for e in browser.received("event")
        if e["kind"] == "separation" and e["body"]["lost"] is lost
    ]


async def test_two_vehicles_closing_raise_the_alarm_on_both_and_the_lower_priority_holds_once(
    gcs: Gcs, base_url: str
) -> None:
    # The low-priority parcel starts first: priority decides before the start order.
    low = await launch(gcs, base_url, priority=0, north_m=-10.0, east_m=60.0, east_step_m=-2.0)
    high = await launch(gcs, base_url, priority=5, north_m=10.0, east_m=-100.0, east_step_m=2.0)
    browser = await Browser.connect(base_url, f"token={bearer(gcs)}")
    flyers = [low, high]

    await fly_until(flyers, lambda: bool(low.commands(CommandAction.HOLD)))
    [hold] = low.commands(CommandAction.HOLD)
    await low.agent.expect(Command, lambda c: c.command_id == hold.command_id)
    low.moving = False
    await answer(low, hold, AgentState.HOLD)
    await fly_until(flyers, lambda: len(separation_events(browser, lost=True)) == 2)
    by_vehicle = {e["vehicle_id"]: e for e in separation_events(browser, lost=True)}
    assert set(by_vehicle) == {low.vehicle_id, high.vehicle_id}
    mine, theirs = by_vehicle[low.vehicle_id], by_vehicle[high.vehicle_id]
    assert mine["delivery_id"] == low.delivery_id and theirs["delivery_id"] == high.delivery_id
    assert mine["body"]["other_vehicle_id"] == high.vehicle_id
    assert (
        mine["body"]["gives_way_delivery_id"]
        == theirs["body"]["gives_way_delivery_id"]
        == low.delivery_id
    )
    assert mine["body"]["horizontal_m"] < 30.0
    assert "this vehicle gives way and holds" in mine["message"]
    assert mine["body"]["vertical_m"] == theirs["body"]["vertical_m"] == 0.0

    # The operator resumes it while the other is still close: no second hold.
    high.moving = False
    resume_id = await issue(gcs, low.delivery_id, "resume")
    resume = await low.agent.expect(Command, lambda c: c.command_id == resume_id)
    await answer(low, resume, AgentState.ENROUTE)
    await keep_flying(flyers, steps=20)  # time for a second hold to come, were there one
    await known(gcs.runtime.link).separation.settled()
    assert separation_events(browser, lost=False) == []

    # The other flies on; once apart, both hear it.
    high.moving = True
    await fly_until(flyers, lambda: len(separation_events(browser, lost=False)) == 2)
    regained = {e["vehicle_id"]: e for e in separation_events(browser, lost=False)}
    assert set(regained) == {low.vehicle_id, high.vehicle_id}
    assert regained[low.vehicle_id]["body"]["horizontal_m"] >= 35.0
    assert regained[low.vehicle_id]["message"].startswith("separation regained")

    assert [c.action for c in low.agent.received(Command)] == []  # nothing more came
    assert high.agent.received(Command) == []
    assert len(separation_events(browser, lost=True)) == 2
    detail = expect(await gcs.viewer.get(f"/api/deliveries/{low.delivery_id}"), 200)
    holds = [c for c in detail["commands"] if c["action"] == "hold"]
    assert [(c["command_id"], c["issued_by_id"], c["status"]) for c in holds] == [
        (hold.command_id, None, "succeeded")
    ]
    assert [(e["kind"], e["body"]["lost"]) for e in detail["events"] if e["kind"] == "separation"] == [
        ("separation", True), ("separation", False),
    ]  # fmt: skip
    audit = expect(await gcs.admin.get("/api/audit", params={"action": "delivery.command"}), 200)
    [by_system] = [a for a in audit["items"] if a["detail"].get("command_id") == hold.command_id]
    assert by_system["actor"] == "system" and by_system["user_id"] is None
    assert f"delivery {high.delivery_id}" in by_system["detail"]["reason"]
    for flyer in flyers:
        await flyer.agent.close()
    await browser.inbox.aclose()


async def test_a_vehicle_of_another_gcs_process_is_followed_over_the_hub(gcs: Gcs) -> None:
    """Telemetry published live by another process puts that vehicle in the watch."""
    link = known(gcs.runtime.link)
    vehicle_id, _ = await token_for(gcs)  # its link is not here
    lat, lon = FRAME.reproject(5.0, 5.0)
    telemetry = Telemetry(
        seq=1, delivery_id=77, state=AgentState.ENROUTE, lat_deg=lat, lon_deg=lon,
        alt_amsl_m=101.0, in_air=True, autopilot_connected=True,
    )  # fmt: skip
    live = LiveTelemetry(vehicle_id=vehicle_id, received_at=utc_now(), telemetry=telemetry)
    item = Item("telemetry", vehicle_id, live.model_dump_json())
    await link.hub.publish(topics.LIVE, pack([item]))

    async def followed() -> bool:
        return link.separation.watch.fix(vehicle_id) is not None

    await eventually(followed)
    fix = known(link.separation.watch.fix(vehicle_id))
    assert (fix.delivery_id, fix.alt_amsl) == (77, 101.0)


@pytest.mark.redis
async def test_two_processes_record_and_hold_once(
    make_served: Callable[..., Awaitable[tuple[Gcs, str]]], redis_prefix: str
) -> None:
    """Each vehicle's link on its own GCS process: the conflict is recorded once, by the
    process that holds the vehicle that gives way, and it is held once."""
    shared = {**SETTINGS, "redis_url": require_redis(), "redis_prefix": redis_prefix}
    one, one_url = await make_served(**shared)
    two, two_url = await make_served(**shared)
    high = await launch(one, one_url, priority=5, north_m=10.0, east_m=-60.0, east_step_m=2.0)
    low = await launch(two, two_url, priority=0, north_m=-10.0, east_m=60.0, east_step_m=-2.0)
    browser = await Browser.connect(one_url, f"token={bearer(one)}")
    await fly_until([low, high], lambda: bool(low.commands(CommandAction.HOLD)))
    [hold] = low.commands(CommandAction.HOLD)
    low.moving = high.moving = False
    await answer(low, hold, AgentState.HOLD)
    await fly_until([low, high], lambda: len(separation_events(browser, lost=True)) >= 2)
    await keep_flying([low, high], steps=20)  # time for a duplicate to show up, were there one
    for process in (one, two):
        await known(process.runtime.link).separation.settled()
    assert len(separation_events(browser, lost=True)) == 2
    assert low.commands(CommandAction.HOLD) == [hold] and high.agent.received(Command) == []
    for flyer in (low, high):
        await flyer.agent.close()
    await browser.inbox.aclose()
