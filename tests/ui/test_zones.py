"""Zones on the route map in Chromium: draw a keep-out zone, see the leg through it in red,
plan around it. The zones are removed afterwards: the GCS process serves the whole package."""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator

import pytest
from playwright.sync_api import Page, expect

from tests.support.gcs_client import DESTINATION
from tests.ui.pages import click_map_at
from tests.ui.sync_gcs import SyncGcs

pytestmark = pytest.mark.browser

WAYPOINT = {"lat": 36.38350, "lon": 127.36680}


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
