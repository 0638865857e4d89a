"""The live map and its alarms, fed by a scripted agent over the real agent link of a
real GCS: the panel follows the telemetry, the vehicle moves on the map, a lost link
raises an alarm that outlives the restore until it is acknowledged."""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Page, expect

from tests.ui.scripted_agent import AgentThread
from tests.ui.sync_gcs import SyncGcs

pytestmark = pytest.mark.browser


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
    # The map fits every vehicle the GCS knows (other tests' too, kilometres apart): at that
    # scale 8 m/s can take seconds to move the marker by a pixel.
    page.wait_for_function(
        "([sel, before]) => document.querySelector(sel)?.style.transform !== before",
        arg=[f".veh-icon[title='{name}']", before],
        timeout=20_000,
    )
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
