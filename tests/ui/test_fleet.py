"""The fleet screen against a real GCS process and scripted agents over the real agent
link: every vehicle with its link, operational status, battery and current delivery,
kept live; sorting and filtering; a click opens the live map on the vehicle; an admin
puts a vehicle into maintenance and back, and sees what the GCS refuses; a viewer cannot."""

from __future__ import annotations

import re
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Locator, Page, expect

from skydrop_contracts.geo import LocalProjection
from tests.support.gcs_client import HOME, sample_points
from tests.ui.pages import log_in
from tests.ui.scripted_agent import AgentThread
from tests.ui.sync_gcs import SyncGcs

pytestmark = pytest.mark.browser

Shot = Callable[[Page, str], Path]


@dataclass
class FleetWorld:
    """Four vehicles named ``<prefix>-alpha`` … ``-delta``: alpha flying a started delivery,
    bravo offline in maintenance, charlie online with a planned delivery, delta offline."""

    prefix: str
    ids: dict[str, int]
    agents: dict[str, AgentThread]
    alpha_delivery: int
    charlie_delivery: int

    def name(self, short: str) -> str:
        return f"{self.prefix}-{short}"


@pytest.fixture(scope="module")
def world(gcs: SyncGcs) -> Iterator[FleetWorld]:
    prefix = f"fl{uuid.uuid4().hex[:4]}"
    ids: dict[str, int] = {}
    tokens: dict[str, str] = {}
    for short in ("alpha", "bravo", "charlie", "delta"):
        vehicle, tokens[short] = gcs.run(gcs.api.create_vehicle(f"{prefix}-{short}"))
        ids[short] = vehicle["id"]
    here = LocalProjection(HOME["lat"], HOME["lon"], HOME["alt_amsl"])

    def scripted(short: str, north_m: float, east_m: float, **options: Any) -> AgentThread:
        # Apart from each other and from other tests' vehicles at the home pad; slow, so
        # a centred map stays centred while the test looks.
        centre = LocalProjection(*here.reproject(north_m, east_m), HOME["alt_amsl"])
        return AgentThread(gcs.url, tokens[short], centre, radius_m=20.0, **options)

    agents = {
        "alpha": scripted("alpha", 300.0, 0.0, speed_m_s=1.0, accept_commands=True),
        "charlie": scripted("charlie", 0.0, 300.0, speed_m_s=0.5),
    }
    alpha = agents["alpha"]
    agents["charlie"].overrides["battery_pct"] = 41.0
    try:
        for agent in agents.values():
            agent.fly()
        gcs.run(gcs.api.wait_vehicle_online(ids["alpha"]))
        gcs.run(gcs.api.wait_vehicle_online(ids["charlie"]))
        flying = gcs.run(gcs.api.create_delivery(vehicle_id=ids["alpha"], points=sample_points()))
        gcs.run(gcs.api.start_delivery(flying["id"]))
        alpha.overrides["delivery_id"] = flying["id"]
        planned = gcs.run(gcs.api.create_delivery(vehicle_id=ids["charlie"]))
        set_ops(gcs, ids["bravo"], "maintenance", "motor 3 vibration")
        yield FleetWorld(prefix, ids, agents, flying["id"], planned["id"])
    finally:
        for agent in agents.values():
            agent.close()


def set_ops(gcs: SyncGcs, vehicle_id: int, status: str, reason: str = "") -> None:
    r = gcs.client("admin").put(
        f"/api/vehicles/{vehicle_id}/ops-status", json={"status": status, "reason": reason}
    )
    assert r.status_code == 200, r.text


def ops_of(gcs: SyncGcs, vehicle_id: int) -> tuple[str, str]:
    v = gcs.client("admin").get(f"/api/vehicles/{vehicle_id}").json()
    return v["ops_status"], v["ops_reason"]


def open_fleet(page: Page, world: FleetWorld) -> Locator:
    """The fleet screen from the nav, filtered to this test's vehicles; returns the table."""
    page.get_by_role("navigation", name="Screens").get_by_role("link", name="Fleet").click()
    expect(page).to_have_url(re.compile(r"#/fleet$"))
    page.get_by_label("Filter vehicles by name").fill(world.prefix)
    table = page.get_by_role("table", name="Fleet")
    expect(table.locator("tbody tr[data-vehicle]")).to_have_count(4)
    return table


def row(table: Locator, world: FleetWorld, short: str) -> Locator:
    return table.locator(f"tr[data-vehicle='{world.ids[short]}']")


def cell(table: Locator, world: FleetWorld, short: str, field: str) -> Locator:
    return row(table, world, short).locator(f"td[data-field={field}]")


def expect_ops(
    table: Locator, world: FleetWorld, short: str, status: str, reason: str = ""
) -> None:
    ops = cell(table, world, short, "ops")
    expect(ops.locator(".badge")).to_have_text(status)
    expect(ops.locator("[data-field=reason]")).to_have_text(reason)


def expect_order(table: Locator, world: FleetWorld, shorts: list[str]) -> None:
    names = table.locator("tbody tr[data-vehicle] td[data-field=name] a")
    expect(names).to_have_text([world.name(s) for s in shorts])


def test_the_fleet_lists_every_vehicle_live_sorts_filters_and_opens_the_live_map(
    page: Page, world: FleetWorld, gcs: SyncGcs, shot: Shot
) -> None:
    log_in(page, "viewer")
    table = open_fleet(page, world)
    expect(page.get_by_role("status", name="Vehicles shown")).to_have_text(
        re.compile(r"^4 of \d+ vehicles$")
    )

    expect(cell(table, world, "alpha", "link")).to_have_text("online · 12 ms")
    expect_ops(table, world, "alpha", "In flight")
    expect(cell(table, world, "alpha", "battery")).to_have_text("88 %")
    expect(cell(table, world, "alpha", "delivery")).to_have_text(
        re.compile(rf"^#{world.alpha_delivery} · (Starting|In flight)$")
    )
    expect(cell(table, world, "alpha", "progress")).to_have_text(re.compile(r"^\s*\d+ %$"))
    expect(cell(table, world, "bravo", "link")).to_have_text("offline")
    expect_ops(table, world, "bravo", "Maintenance", "motor 3 vibration")
    expect(cell(table, world, "bravo", "battery")).to_have_text("—")
    expect(cell(table, world, "bravo", "delivery")).to_have_text("—")
    expect_ops(table, world, "charlie", "Available")
    expect(cell(table, world, "charlie", "battery")).to_have_text("41 %")
    expect(cell(table, world, "charlie", "delivery")).to_have_text(
        f"#{world.charlie_delivery} · Planned"
    )
    expect(cell(table, world, "charlie", "progress")).to_have_text(re.compile(r"not started"))
    expect(cell(table, world, "delta", "link")).to_have_text("offline")
    expect_ops(table, world, "delta", "Available")
    # A viewer sees no maintenance controls.
    expect(table.get_by_role("button", name=re.compile("maintenance|available"))).to_have_count(0)
    expect(table.get_by_role("columnheader", name="Maintenance")).to_have_count(0)
    shot(page, "fleet")

    # Sorting: by name to start; a header click sorts by it, a second click reverses.
    expect_order(table, world, ["alpha", "bravo", "charlie", "delta"])
    battery = table.get_by_role("columnheader", name="Battery")
    battery.get_by_role("button").click()
    expect(battery).to_have_attribute("aria-sort", "ascending")
    expect_order(table, world, ["charlie", "alpha", "bravo", "delta"])  # no battery: last
    battery.get_by_role("button").click()
    expect(battery).to_have_attribute("aria-sort", "descending")
    expect_order(table, world, ["alpha", "charlie", "bravo", "delta"])
    table.get_by_role("columnheader", name="Status").get_by_role("button").click()
    expect(battery).to_have_attribute("aria-sort", "none")
    expect_order(table, world, ["charlie", "delta", "alpha", "bravo"])

    # Filtering: by status, and by name.
    page.get_by_label("Filter by status").select_option("maintenance")
    expect_order(table, world, ["bravo"])
    page.get_by_label("Filter by status").select_option("")
    page.get_by_label("Filter vehicles by name").fill(f"{world.prefix}-CHAR")
    expect_order(table, world, ["charlie"])
    page.get_by_label("Filter vehicles by name").fill("no such vehicle")
    expect(table.locator("tbody")).to_have_text("No vehicle matches the filter.")
    page.get_by_label("Filter vehicles by name").fill(world.prefix)
    expect(table.locator("tbody tr[data-vehicle]")).to_have_count(4)

    # Live: the battery follows the stream; the operational status the periodic refresh.
    world.agents["alpha"].overrides["battery_pct"] = 55.0
    expect(cell(table, world, "alpha", "battery")).to_have_text("55 %")
    set_ops(gcs, world.ids["delta"], "maintenance", "annual inspection")
    try:
        expect_ops(table, world, "delta", "Maintenance", "annual inspection")
    finally:
        set_ops(gcs, world.ids["delta"], "available")
    expect_ops(table, world, "delta", "Available")

    # A click on the vehicle opens the live map centred on it, close in, highlighted.
    cell(table, world, "alpha", "battery").click()
    expect(page).to_have_url(re.compile(rf"#/live\?vehicle={world.ids['alpha']}$"))
    expect_focused(page, world.name("alpha"))
    expect(page.get_by_role("link", name=f"Open delivery #{world.alpha_delivery}")).to_be_visible()
    shot(page, "fleet-live-focus")

    # The same address opened afresh (a bookmark): centred once the vehicle is heard of.
    page.goto(f"/#/live?vehicle={world.ids['charlie']}")
    page.reload()
    expect_focused(page, world.name("charlie"))


def expect_focused(page: Page, name: str) -> None:
    """The live map shows ``name`` highlighted, alone, in the middle, close in; its panel selected."""
    marker = page.locator(f".veh-icon[title='{name}']")
    expect(marker).to_have_class(re.compile(r"\bfocused\b"))
    expect(page.locator(".veh-icon.focused")).to_have_count(1)
    expect(page.get_by_role("article", name=f"Vehicle {name}")).to_have_class(
        re.compile(r"\bselected\b")
    )
    scale = page.locator(".leaflet-control-scale-line").inner_text()
    assert re.fullmatch(r"(\d+) m", scale) and int(scale.split()[0]) <= 100, scale
    map_box = page.get_by_role("application", name="Live map").bounding_box()
    marker_box = marker.bounding_box()
    assert map_box and marker_box
    dx = marker_box["x"] + marker_box["width"] / 2 - (map_box["x"] + map_box["width"] / 2)
    dy = marker_box["y"] + marker_box["height"] / 2 - (map_box["y"] + map_box["height"] / 2)
    assert abs(dx) < 40 and abs(dy) < 40, f"{name} is {dx:.0f}, {dy:.0f} px off the centre"


def test_an_admin_sets_maintenance_and_back_and_sees_what_is_refused_a_viewer_cannot(
    new_page: Callable[[], Page], world: FleetWorld, gcs: SyncGcs, shot: Shot
) -> None:
    page = log_in(new_page(), "admin", gcs.process.admin_password)
    table = open_fleet(page, world)
    charlie = world.name("charlie")

    row(table, world, "charlie").get_by_role(
        "button", name=f"Put {charlie} into maintenance"
    ).click()
    form = row(table, world, "charlie").get_by_role("form", name=f"Maintenance of {charlie}")
    form.get_by_role("button", name="Set maintenance").click()  # no reason
    refused = row(table, world, "charlie").get_by_role("alert")
    expect(refused).to_have_text(f"{charlie} is unchanged: maintenance needs a reason")
    reason = form.get_by_label(f"Maintenance reason for {charlie}")
    expect(reason).to_have_attribute("aria-invalid", "true")
    assert ops_of(gcs, world.ids["charlie"]) == ("available", "")

    reason.fill("propeller swap")
    form.get_by_role("button", name="Set maintenance").click()
    expect_ops(table, world, "charlie", "Maintenance", "propeller swap")
    expect(page.get_by_role("status", name="Fleet notice")).to_have_text(
        f"{charlie} is in maintenance: propeller swap"
    )
    expect(refused).to_have_count(0)
    assert ops_of(gcs, world.ids["charlie"]) == ("maintenance", "propeller swap")
    shot(page, "fleet-maintenance")

    # The GCS refuses maintenance for a vehicle in flight; the screen says so, in its words.
    alpha = world.name("alpha")
    alpha_row = row(table, world, "alpha")
    alpha_row.get_by_role("button", name=f"Put {alpha} into maintenance").click()
    alpha_row.get_by_label(f"Maintenance reason for {alpha}").fill("camera check")
    alpha_row.get_by_role("button", name="Set maintenance").click()
    expect(alpha_row.get_by_role("alert")).to_have_text(
        f"{alpha} is unchanged: vehicle {alpha!r} is flying delivery {world.alpha_delivery}; "
        "change its status after it lands"
    )
    assert ops_of(gcs, world.ids["alpha"])[0] == "in_flight"
    alpha_row.get_by_role("button", name="Cancel").click()
    expect(alpha_row.get_by_role("button", name=f"Put {alpha} into maintenance")).to_be_visible()

    # A viewer, meanwhile, sees the maintenance and no control; the API refuses it too.
    viewer = log_in(new_page(), "viewer")
    viewer_table = open_fleet(viewer, world)
    expect_ops(viewer_table, world, "charlie", "Maintenance", "propeller swap")
    expect(
        viewer_table.get_by_role("button", name=re.compile("maintenance|available"))
    ).to_have_count(0)
    refused_api = gcs.client("viewer").put(
        f"/api/vehicles/{world.ids['charlie']}/ops-status", json={"status": "available"}
    )
    assert refused_api.status_code == 403

    row(table, world, "charlie").get_by_role("button", name=f"Make {charlie} available").click()
    expect_ops(table, world, "charlie", "Available")
    assert ops_of(gcs, world.ids["charlie"]) == ("available", "")
    expect_ops(viewer_table, world, "charlie", "Available")  # the viewer's screen refreshed
