"""The airspace on the live map in Chromium: the zones in force now (a keep-out zone in red,
the keep-in operating area as an outline) and a known obstacle lie under the vehicles, a zone
not yet in force is left off, and a geofence breach raises an alarm naming the zone the
agent's event names. The zones are removed afterwards: the GCS process serves the package."""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Page, expect

from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.link import Event, encode
from tests.support.gcs_client import HOME
from tests.ui.scripted_agent import AgentThread
from tests.ui.sync_gcs import SyncGcs

pytestmark = pytest.mark.browser


def square(centre_lat: float, centre_lon: float, half_deg: float) -> dict[str, Any]:
    corners = [
        (-half_deg, -half_deg),
        (-half_deg, half_deg),
        (half_deg, half_deg),
        (half_deg, -half_deg),
    ]
    return {
        "type": "polygon",
        "vertices": [{"lat": centre_lat + a, "lon": centre_lon + b} for a, b in corners],
    }


def store_zone(gcs: SyncGcs, name: str, kind: str, geometry: dict[str, Any], **fields: Any) -> int:
    body = {
        "name": name,
        "kind": kind,
        "geometry": geometry,
        "floor_amsl_m": 0.0,
        "ceiling_amsl_m": 300.0,
        **fields,
    }
    answer = gcs.client("operator").post("/api/zones", json=body)
    assert answer.status_code == 201, answer.text
    zone_id: int = answer.json()["id"]
    return zone_id


@pytest.fixture
def airspace(gcs: SyncGcs) -> Iterator[dict[str, int]]:
    lat, lon = HOME["lat"], HOME["lon"]
    later = datetime.now(UTC) + timedelta(hours=2)
    yield {
        "keep_out": store_zone(
            gcs, "hospital helipad", "keep_out", square(lat + 0.0003, lon, 0.0001)
        ),
        "keep_in": store_zone(gcs, "operating area", "keep_in", square(lat, lon, 0.0012)),
        "obstacle": store_zone(
            gcs,
            "mast",
            "obstacle",
            {"type": "circle", "center": {"lat": lat, "lon": lon + 0.0004}, "radius_m": 3.0},
            ceiling_amsl_m=120.0,
        ),
        "later": store_zone(
            gcs,
            "air show",
            "keep_out",
            square(lat - 0.0003, lon, 0.0001),
            active_from=later.isoformat(),
        ),
    }
    admin = gcs.client("admin")
    for zone in admin.get("/api/zones", params={"limit": 500}).json()["items"]:
        assert admin.delete(f"/api/zones/{zone['id']}").status_code == 204


@pytest.fixture
def flying(gcs: SyncGcs) -> Iterator[tuple[str, AgentThread]]:
    vehicle, token = gcs.run(gcs.api.create_vehicle("airspace-hexa"))
    agent = AgentThread(gcs.url, token, radius_m=15.0)
    yield vehicle["name"], agent
    agent.close()


def test_the_live_map_shows_the_zones_in_force_under_the_vehicles_and_names_a_breached_one(
    login: Callable[[str], Page],
    shot: Callable[[Page, str], Path],
    airspace: dict[str, int],
    flying: tuple[str, AgentThread],
) -> None:
    name, agent = flying
    agent.fly()
    page = login("viewer")
    page.goto("/#/live")
    overlay = page.locator(".leaflet-overlay-pane")
    keep_out = overlay.locator(f"path.zone-keep_out[data-zone='{airspace['keep_out']}']")
    expect(keep_out).to_have_count(1)
    expect(keep_out).to_have_attribute("stroke", "#c62828")
    keep_in = overlay.locator(f"path.zone-keep_in[data-zone='{airspace['keep_in']}']")
    expect(keep_in).to_have_count(1)
    expect(keep_in).to_have_attribute("stroke-dasharray", "8 6")  # an outline, barely filled
    expect(keep_in).to_have_attribute("fill-opacity", "0.04")
    expect(
        overlay.locator(f"path.zone-obstacle[data-zone='{airspace['obstacle']}']")
    ).to_have_count(1)
    expect(overlay.locator(f"path[data-zone='{airspace['later']}']")).to_have_count(0)  # not yet

    # The vehicle is drawn over them: its marker in the pane above the shapes' pane.
    vehicle = page.locator(f".leaflet-marker-pane .veh-icon[title='{name}']")
    expect(vehicle).to_be_visible()
    panes = page.evaluate(
        """() => ['overlay', 'marker'].map((p) =>
            Number(getComputedStyle(document.querySelector(`.leaflet-${p}-pane`)).zIndex))"""
    )
    assert panes[0] < panes[1], panes
    # The live map follows the vehicle, so the shape is never still for a pointer: the event.
    keep_out.dispatch_event("mouseover")
    expect(
        page.locator(".leaflet-tooltip", has_text="hospital helipad (keep-out zone")
    ).to_be_visible()

    breach = Event(
        seq=10_000,
        kind=EventKind.GEOFENCE_BREACH,
        state=AgentState.HOLD,
        message="geofence breached at hospital helipad (Geofence: approaching or outside geofence)",
        body={"zones": ["hospital helipad"], "gf_action": 2, "text": "Geofence: approaching"},
    )
    assert agent.agent.ws is not None
    agent.run(agent.agent.ws.send(encode(breach)))
    alarm = page.get_by_role("alert", name="Alarms").locator("[data-alarm^='geofence_breach']")
    expect(alarm).to_contain_text(f"{name}: geofence breached at hospital helipad: PX4 holds")
    shot(page, "live-airspace")
    alarm.get_by_role("button", name=re.compile("^Acknowledge")).click()
    expect(alarm).to_have_count(0)
