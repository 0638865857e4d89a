"""The live map and its alarms, fed by a scripted agent over the real agent link of a
real GCS: the panel follows the telemetry, the vehicle moves on the map, a lost link
raises an alarm that outlives the restore until it is acknowledged."""

from __future__ import annotations

import asyncio
import re
import threading
from collections.abc import Callable, Coroutine, Iterator
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Page, expect

from skydrop_contracts.enums import AgentState
from skydrop_contracts.geo import LocalProjection
from tests.support.gcs_client import HOME
from tests.ui.scripted_agent import ScriptedAgent, circling
from tests.ui.sync_gcs import SyncGcs

pytestmark = pytest.mark.browser


class AgentThread:
    """A scripted agent on its own event loop, streaming 5 Hz telemetry while ``flying``."""

    def __init__(self, gcs_url: str, token: str) -> None:
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()
        self.agent = ScriptedAgent(gcs_url, token)
        self.centre = LocalProjection(HOME["lat"], HOME["lon"], HOME["alt_amsl"])
        self.overrides: dict[str, Any] = {}
        self._task: asyncio.Future[None] | None = None

    def run(self, coro: Coroutine[Any, Any, Any]) -> Any:
        return asyncio.run_coroutine_threadsafe(coro, self.loop).result(15)

    async def _stream(self) -> None:
        t = 0.0
        while True:
            await self.agent.send(
                circling(self.centre, 40.0, 0.0, t, self.agent.seq, **self.overrides)
            )
            t += 0.2
            await asyncio.sleep(0.2)

    def fly(self) -> None:
        self.run(self.agent.connect(AgentState.ENROUTE))

        async def start() -> None:
            self._task = asyncio.ensure_future(self._stream())

        self.run(start())

    def drop_link(self) -> None:
        async def stop() -> None:
            if self._task:
                self._task.cancel()
            await self.agent.close()

        self.run(stop())

    def close(self) -> None:
        self.drop_link()
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(5)


@pytest.fixture
def live_vehicle(gcs: SyncGcs) -> Iterator[tuple[str, AgentThread]]:
    vehicle, token = gcs.run(gcs.api.create_vehicle("live-hexa"))
    agent = AgentThread(gcs.url, token)
    yield vehicle["name"], agent
    agent.close()


def marker_transform(page: Page, name: str) -> str:
    return page.locator(f".veh-icon[title='{name}']").evaluate("el => el.style.transform")


def test_panel_follows_telemetry_and_a_lost_link_alarm_stays_until_acknowledged(
    login: Callable[[str], Page],
    shot: Callable[[Page, str], Path],
    live_vehicle: tuple[str, AgentThread],
) -> None:
    name, agent = live_vehicle
    page = login("viewer")
    card = page.get_by_role("article", name=f"Vehicle {name}")
    expect(card).to_be_visible()
    agent.fly()
    field = lambda key: card.locator(f"dd[data-field={key}]")  # noqa: E731
    expect(field("amsl")).to_have_text("102.0 m")
    expect(field("agl")).to_have_text("30.0 m (home)")
    expect(field("gs")).to_have_text("8.0 m/s")
    expect(field("gps")).to_have_text("3D · 14 sats")
    expect(field("batt")).to_have_text("88 %")
    expect(field("mode")).to_have_text("MISSION")
    expect(field("agent")).to_have_text("Enroute")
    expect(field("home")).to_have_text("40 m")
    expect(field("gcs")).to_have_text(re.compile(r"12 ms · loss"))
    expect(card.locator(".badge")).to_have_text("online")

    before = marker_transform(page, name)
    page.wait_for_timeout(600)
    assert marker_transform(page, name) != before, "the vehicle does not move on the map"
    expect(page.locator(".leaflet-overlay-pane path")).not_to_have_count(0)  # its trail
    shot(page, "live-map")

    alarms = page.get_by_role("alert", name="Alarms")
    agent.drop_link()
    alarm = alarms.locator("[data-alarm]", has_text=f"{name}: GCS link lost")
    expect(alarm).to_be_visible()
    expect(alarm).to_contain_text("still lost")
    expect(card).to_have_class(re.compile("stale"), timeout=8000)
    expect(field("gcs")).to_have_text("LOST")
    shot(page, "live-link-lost")

    agent.fly()
    expect(card.locator(".badge")).to_have_text("online")
    expect(alarm).to_contain_text("restored")  # still on screen: nobody has seen it yet
    alarm.get_by_role("button", name=re.compile("^Acknowledge")).click()
    expect(alarm).to_have_count(0)

    agent.overrides["autopilot_connected"] = False
    ap_alarm = alarms.locator("[data-alarm]", has_text=f"{name}: autopilot link lost")
    expect(ap_alarm).to_be_visible()
    expect(field("ap")).to_have_text("LOST")
