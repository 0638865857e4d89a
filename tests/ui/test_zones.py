"""Zones on the route map in Chromium: draw a keep-out zone, see the leg through it in red,
plan around it; edit a zone's ceiling and outline, delete one and see the leg clear; a
viewer sees zones and no control. The zones are removed afterwards: the GCS process
serves the whole package."""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Page, expect

from tests.support.gcs_client import DESTINATION
from tests.ui.pages import click_map_at, drag_to, map_xy
from tests.ui.sync_gcs import SyncGcs

pytestmark = pytest.mark.browser

WAYPOINT = {"lat": 36.38350, "lon": 127.36680}
#: Half the side of the stored zones' square, degrees (about 27 m north-south, 21 m east-west).
Z = 0.00024


def square_zone(gcs: SyncGcs, name: str) -> dict[str, Any]:
    """A keep-out square around WAYPOINT, stored by the operator: corners SW, SE, NE, NW."""
    corners = [(-Z, -Z), (-Z, Z), (Z, Z), (Z, -Z)]
    vertices = [{"lat": WAYPOINT["lat"] + a, "lon": WAYPOINT["lon"] + b} for a, b in corners]
    body = {
        "name": name,
        "geometry": {"type": "polygon", "vertices": vertices},
        "floor_amsl_m": 0.0,
        "ceiling_amsl_m": 300.0,
    }
    answer = gcs.client("operator").post("/api/zones", json=body)
    assert answer.status_code == 201, answer.text
    zone: dict[str, Any] = answer.json()
    return zone


def open_route_map(page: Page, vehicle: str) -> None:
    page.goto("/#/deliveries/new")
    page.get_by_label("Vehicle", exact=True).select_option(label=f"{vehicle} (offline)")
    page.get_by_text("Airspace: zones and obstacles").click()


@pytest.fixture
def no_zones_left(gcs: SyncGcs) -> Iterator[None]:
    yield
    admin = gcs.client("admin")
    for zone in admin.get("/api/zones", params={"limit": 500}).json()["items"]:
        assert admin.delete(f"/api/zones/{zone['id']}").status_code == 204


def test_draw_a_zone_see_the_leg_through_it_in_red_and_plan_around_it(
    login: Callable[[str], Page], gcs: SyncGcs, no_zones_left: None
) -> None:
    gcs.run(gcs.api.create_vehicle("zone-hexa"))
    parcel = gcs.run(gcs.api.create_parcel(recipient_name="Seo-yeon Lee", weight_kg=1.0))
    page = login("operator")
    page.goto(f"/#/deliveries/new?parcel={parcel['id']}")
    page.get_by_label("Vehicle", exact=True).select_option(label="zone-hexa (offline)")
    points = page.get_by_role("table", name="Delivery points").locator("tbody tr[data-point]")
    expect(points).to_have_count(1)

    page.get_by_text("Airspace: zones and obstacles").click()
    page.get_by_label("Zone name").fill("school yard")
    page.get_by_role("button", name="Draw zone").click()
    d = 0.00012  # about 13 m
    for dlat, dlon in ((-d, -d), (-d, d), (d, d), (d, -d)):
        click_map_at(page, WAYPOINT["lat"] + dlat, WAYPOINT["lon"] + dlon)
    expect(page.get_by_role("status", name="Zone drawing")).to_contain_text("4 so far")
    expect(points).to_have_count(1)  # corners are not route points
    page.get_by_role("button", name="Save zone").click()
    expect(page.get_by_role("status", name="Zone drawing")).to_have_text("Saved zone school yard.")
    expect(page.locator("path.zone-keep_out")).to_have_count(1)
    [stored] = gcs.client("viewer").get("/api/zones").json()["items"]
    assert stored["name"] == "school yard" and len(stored["geometry"]["vertices"]) == 4

    page.get_by_label("Altitude for new points (m AMSL)").fill("102")
    click_map_at(page, WAYPOINT["lat"], WAYPOINT["lon"])
    click_map_at(page, DESTINATION["lat"], DESTINATION["lon"])
    expect(points).to_have_count(3)
    page.get_by_label("Altitude of point 3 (m AMSL)").fill(str(DESTINATION["alt_amsl"]))
    page.get_by_label("Altitude of point 3 (m AMSL)").press("Tab")
    expect(page.locator("path.leg-violation")).to_have_count(2)
    check = page.get_by_role("region", name="Airspace check")
    expect(check).to_contain_text("crosses keep-out zone 'school yard'")

    page.get_by_role("button", name="Plan around").click()
    expect(page.locator("path.leg-violation")).to_have_count(0)
    expect(check).to_have_text("")
    expect(points).not_to_have_count(3)
    page.get_by_role("button", name="Save delivery").click()
    expect(page).to_have_url(re.compile(r"#/deliveries/\d+$"))


def test_edit_a_zones_ceiling_and_outline_and_see_it_saved_and_redrawn(
    login: Callable[[str], Page],
    gcs: SyncGcs,
    no_zones_left: None,
    shot: Callable[[Page, str], Path],
) -> None:
    gcs.run(gcs.api.create_vehicle("zone-edit-hexa"))
    zone = square_zone(gcs, "depot yard")
    page = login("operator")
    open_route_map(page, "zone-edit-hexa")
    stored = page.locator(f'path.zone-keep_out[data-zone="{zone["id"]}"]')
    before = stored.bounding_box()
    assert before
    page.get_by_role("list", name="Stored zones").get_by_role("button", name="depot yard").click()
    editor = page.get_by_role("form", name="Edit zone")
    expect(editor.get_by_label("Ceiling (m AMSL)", exact=True)).to_have_value("300")
    expect(stored).to_have_count(0)  # the editor draws it, with a handle on each corner
    expect(page.locator(".zone-handle-corner")).to_have_count(4)

    editor.get_by_label("Ceiling (m AMSL)", exact=True).fill("120")
    far = {"lat": WAYPOINT["lat"] + 1.6 * Z, "lon": WAYPOINT["lon"] + 1.6 * Z}
    drag_to(page, page.get_by_title("Zone corner 3"), *map_xy(page, far["lat"], far["lon"]))
    shot(page, "zone editor")
    editor.get_by_role("button", name="Save changes").click()
    expect(page.get_by_role("status", name="Zone editing")).to_have_text("Saved zone depot yard.")

    saved = gcs.client("viewer").get(f"/api/zones/{zone['id']}").json()
    assert saved["ceiling_amsl_m"] == 120.0
    corner = saved["geometry"]["vertices"][2]
    assert abs(corner["lat"] - far["lat"]) < 3e-5 and abs(corner["lon"] - far["lon"]) < 3e-5
    assert saved["geometry"]["vertices"][:2] == zone["geometry"]["vertices"][:2]
    expect(page.get_by_role("list", name="Stored zones")).to_contain_text(
        "depot yard (keep-out zone, 0–120 m AMSL)"
    )
    expect(stored).to_have_count(1)
    after = stored.bounding_box()
    assert (
        after
        and after["width"] > before["width"] * 1.2
        and after["height"] > before["height"] * 1.2
    )
    expect(page.locator(".zone-handle")).to_have_count(0)

    # A crossing outline is refused in the page, and nothing is saved.
    page.get_by_role("list", name="Stored zones").get_by_role("button", name="depot yard").click()
    bowtie = {"lat": WAYPOINT["lat"] + 2.2 * Z, "lon": WAYPOINT["lon"]}  # edge 1-2 crosses 3-4
    drag_to(page, page.get_by_title("Zone corner 2"), *map_xy(page, bowtie["lat"], bowtie["lon"]))
    editor.get_by_role("button", name="Save changes").click()
    expect(page.get_by_role("status", name="Zone editing")).to_contain_text("edges cross")
    assert gcs.client("viewer").get(f"/api/zones/{zone['id']}").json() == saved


def test_move_a_circles_centre_and_set_its_radius(
    login: Callable[[str], Page], gcs: SyncGcs, no_zones_left: None
) -> None:
    gcs.run(gcs.api.create_vehicle("zone-circle-hexa"))
    body = {
        "name": "mast",
        "kind": "obstacle",
        "geometry": {"type": "circle", "center": WAYPOINT, "radius_m": 15.0},
        "floor_amsl_m": 72.0,
        "ceiling_amsl_m": 110.0,
    }
    answer = gcs.client("operator").post("/api/zones", json=body)
    assert answer.status_code == 201, answer.text
    zone = answer.json()
    page = login("operator")
    open_route_map(page, "zone-circle-hexa")
    page.get_by_role("button", name="mast").click()
    editor = page.get_by_role("form", name="Edit zone")
    expect(editor.get_by_label("Radius (m)", exact=True)).to_have_value("15")
    there = {"lat": WAYPOINT["lat"] + Z, "lon": WAYPOINT["lon"] - Z}
    drag_to(page, page.get_by_title("Zone centre"), *map_xy(page, there["lat"], there["lon"]))
    editor.get_by_label("Radius (m)", exact=True).fill("40")
    editor.get_by_label("Radius (m)", exact=True).press("Tab")
    editor.get_by_role("button", name="Save changes").click()
    expect(page.get_by_role("status", name="Zone editing")).to_have_text("Saved zone mast.")
    saved = gcs.client("viewer").get(f"/api/zones/{zone['id']}").json()["geometry"]
    assert saved["radius_m"] == 40.0
    assert abs(saved["center"]["lat"] - there["lat"]) < 3e-5
    assert abs(saved["center"]["lon"] - there["lon"]) < 3e-5
    expect(page.locator(f'path.zone-obstacle[data-zone="{zone["id"]}"]')).to_have_count(1)


def test_delete_a_zone_and_the_leg_through_it_clears(
    login: Callable[[str], Page], gcs: SyncGcs, no_zones_left: None
) -> None:
    gcs.run(gcs.api.create_vehicle("zone-delete-hexa"))
    square_zone(gcs, "crane")
    page = login("operator")
    open_route_map(page, "zone-delete-hexa")
    points = page.get_by_role("table", name="Delivery points").locator("tbody tr[data-point]")
    expect(points).to_have_count(1)
    page.get_by_label("Altitude for new points (m AMSL)").fill("102")
    click_map_at(page, WAYPOINT["lat"], WAYPOINT["lon"])
    click_map_at(page, DESTINATION["lat"], DESTINATION["lon"])
    expect(points).to_have_count(3)
    check = page.get_by_role("region", name="Airspace check")
    expect(check).to_contain_text("crosses keep-out zone 'crane'")
    expect(page.locator("path.leg-violation")).to_have_count(2)

    # Picked on the map: the click selects the zone and adds no point.
    page.get_by_role("button", name="Pick a zone on the map").click()
    click_map_at(page, WAYPOINT["lat"] + Z / 2, WAYPOINT["lon"] - Z / 2)
    editor = page.get_by_role("form", name="Edit zone")
    expect(editor.get_by_label("Name", exact=True)).to_have_value("crane")
    expect(points).to_have_count(3)
    # Its ceiling lowered under the route, the legs clear; raised again, they are red again.
    for ceiling, red in (("50", 0), ("300", 2)):
        editor.get_by_label("Ceiling (m AMSL)", exact=True).fill(ceiling)
        editor.get_by_role("button", name="Save changes").click()
        expect(page.get_by_role("status", name="Zone editing")).to_have_text("Saved zone crane.")
        expect(page.locator("path.leg-violation")).to_have_count(red)
        page.get_by_role("list", name="Stored zones").get_by_role("button", name="crane").click()
    editor.get_by_role("button", name="Delete zone").click()
    editor.get_by_role("button", name="Keep it").click()
    expect(editor.get_by_role("button", name="Yes, delete it")).to_have_count(0)
    editor.get_by_role("button", name="Delete zone").click()
    editor.get_by_role("button", name="Yes, delete it").click()
    expect(page.get_by_role("status", name="Zone editing")).to_have_text("Deleted zone crane.")
    expect(page.locator("path.leg-violation")).to_have_count(0)
    expect(check).to_have_text("")
    expect(page.locator("path.zone")).to_have_count(0)
    assert gcs.client("viewer").get("/api/zones").json()["total"] == 0


def test_a_viewer_sees_zones_and_no_control(
    login: Callable[[str], Page], gcs: SyncGcs, no_zones_left: None
) -> None:
    gcs.run(gcs.api.create_vehicle("zone-view-hexa"))
    zone = square_zone(gcs, "stadium")
    page = login("viewer")
    open_route_map(page, "zone-view-hexa")
    expect(page.locator("path.zone-keep_out")).to_have_count(1)
    page.get_by_role("button", name="Pick a zone on the map").click()
    click_map_at(page, WAYPOINT["lat"], WAYPOINT["lon"])
    details = page.get_by_role("region", name="Selected zone")
    expect(details).to_contain_text("stadium (keep-out zone, 0–300 m AMSL)")
    expect(page.get_by_role("form", name="Edit zone")).to_have_count(0)
    for name in ("Save changes", "Delete zone", "Draw zone"):
        expect(page.get_by_role("button", name=name)).to_have_count(0)
    expect(page.locator(".zone-handle")).to_have_count(0)
    fields = ("name", "kind", "geometry", "floor_amsl_m", "ceiling_amsl_m")
    body = {k: zone[k] for k in fields} | {"ceiling_amsl_m": 50.0}
    answer = gcs.client("viewer").put(f"/api/zones/{zone['id']}", json=body)
    assert answer.status_code == 403
