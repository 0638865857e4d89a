"""The screens against a real GCS process (no vehicle flying): login and roles, parcels,
planning a delivery on the map, .plan import, the delivery view and history."""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path

import pytest
from playwright.sync_api import Page, expect

from tests.support.gcs_client import DESTINATION, HOME
from tests.ui.pages import click_map_at
from tests.ui.sync_gcs import SyncGcs

pytestmark = pytest.mark.browser

Login = Callable[[str], Page]
Shot = Callable[[Page, str], Path]


def test_wrong_password_is_refused_on_the_form(page: Page, shot: Shot) -> None:
    page.goto("/")
    page.get_by_label("Username").fill("operator")
    page.get_by_label("Password").fill("not the password")
    page.get_by_role("button", name="Log in").click()
    expect(page.get_by_role("alert")).to_contain_text("wrong username or password")
    shot(page, "login-refused")
    expect(page.get_by_role("navigation", name="Screens")).to_have_count(0)


def test_register_parcel_shows_each_error_next_to_its_field_then_lists_searches_and_cancels(
    login: Login, shot: Shot, gcs: SyncGcs
) -> None:
    page = login("operator")
    page.get_by_role("link", name="Parcels").click()
    form = page.get_by_role("form", name="Register a parcel")
    form.get_by_label("Recipient phone").fill("call me maybe")
    form.get_by_label("Weight (kg)").fill("-2")
    form.get_by_role("button", name="Register parcel").click()

    # Every field the API refused carries its own message; nothing was stored.
    for label in ("Recipient name", "Recipient phone", "Recipient address", "Weight (kg)"):
        expect(form.get_by_label(label)).to_have_attribute("aria-invalid", "true")
    weight_error = form.locator(".field.invalid", has=page.get_by_label("Weight (kg)")).locator(
        ".error"
    )
    expect(weight_error).to_contain_text("greater than 0")
    shot(page, "parcels-validation")
    assert gcs.client("admin").get("/api/parcels", params={"q": "Haruto"}).json()["total"] == 0

    form.get_by_label("Recipient name").fill("Haruto Sato")
    form.get_by_label("Recipient phone").fill("+81 3 1234 5678")
    form.get_by_label("Recipient address").fill("Roof pad 7, Tower B")
    form.get_by_label("Weight (kg)").fill("2.5")
    form.get_by_role("button", name="Register parcel").click()
    expect(page.get_by_text(re.compile(r"Registered parcel \S+"))).to_be_visible()
    expect(form.get_by_label("Weight (kg)")).not_to_have_attribute("aria-invalid", "true")
    stored = gcs.client("admin").get("/api/parcels", params={"q": "Haruto"}).json()["items"]
    assert [(p["recipient_name"], p["weight_kg"], p["status"]) for p in stored] == [
        ("Haruto Sato", 2.5, "registered")
    ]
    code = stored[0]["tracking_code"]

    gcs.run(gcs.api.create_parcel(recipient_name="Someone Else"))
    page.get_by_label("Search parcels").fill("Haruto")
    rows = page.get_by_role("table", name="Parcels").locator("tbody tr")
    expect(rows).to_have_count(1)
    expect(rows.first).to_contain_text(code)
    shot(page, "parcels")

    rows.first.get_by_role("button", name=f"Cancel parcel {code}").click()
    page.get_by_role("alertdialog").get_by_role("button", name="Cancel parcel").click()
    expect(rows.first).to_contain_text("Cancelled")
    assert (
        gcs.client("admin").get(f"/api/parcels/{stored[0]['id']}").json()["status"] == "cancelled"
    )


def test_plan_a_delivery_by_clicking_the_map(login: Login, shot: Shot, gcs: SyncGcs) -> None:
    vehicle, _ = gcs.run(gcs.api.create_vehicle("plan-hexa"))
    parcel = gcs.run(gcs.api.create_parcel(recipient_name="Min-jun Kim", weight_kg=1.0))
    page = login("operator")
    page.goto(f"/#/deliveries/new?parcel={parcel['id']}")
    page.get_by_label("Vehicle", exact=True).select_option(label="plan-hexa (offline)")
    points = page.get_by_role("table", name="Delivery points").locator("tbody tr[data-point]")
    expect(points).to_have_count(1)  # the start is the vehicle's home pad
    page.get_by_label("Altitude for new points (m AMSL)").fill("102")
    waypoint = {"lat": 36.38350, "lon": 127.36680}
    click_map_at(page, waypoint["lat"], waypoint["lon"])
    click_map_at(page, DESTINATION["lat"], DESTINATION["lon"])
    expect(points).to_have_count(3)
    page.get_by_label("Altitude of point 3 (m AMSL)").fill(str(DESTINATION["alt_amsl"]))
    page.get_by_label("Altitude of point 3 (m AMSL)").press("Tab")
    estimate = page.get_by_role("region", name="Estimate")
    expect(estimate.locator("[data-estimate=distance]")).to_have_text(re.compile(r"^1[0-9]{2} m$"))
    expect(estimate.locator("[data-estimate=time]")).not_to_have_text("0:00")
    shot(page, "new-delivery")

    # An impossible altitude is flagged on its point and blocks the save.
    page.get_by_label("Altitude of point 2 (m AMSL)").fill("400")
    page.get_by_label("Altitude of point 2 (m AMSL)").press("Tab")
    expect(points.nth(1)).to_have_class(re.compile("invalid"))
    expect(page.get_by_text("above the start; the limit is 120 m")).to_be_visible()
    expect(page.get_by_role("button", name="Save delivery")).to_be_disabled()
    page.get_by_role("button", name="Undo").click()
    expect(page.get_by_role("button", name="Save delivery")).to_be_enabled()

    page.get_by_role("button", name="Save delivery").click()
    expect(page).to_have_url(re.compile(r"#/deliveries/\d+$"))
    delivery_id = int(page.url.rsplit("/", 1)[1])
    stored = gcs.client("admin").get(f"/api/deliveries/{delivery_id}").json()
    assert stored["vehicle_id"] == vehicle["id"] and stored["parcel_id"] == parcel["id"]
    pts = stored["points"]
    assert len(pts) == 3
    assert (pts[0]["lat"], pts[0]["lon"], pts[0]["alt_amsl"]) == (
        HOME["lat"],
        HOME["lon"],
        HOME["alt_amsl"],
    )
    assert (
        abs(pts[1]["lat"] - waypoint["lat"]) < 2e-5 and abs(pts[1]["lon"] - waypoint["lon"]) < 2e-5
    )
    assert pts[1]["alt_amsl"] == 102
    assert (
        abs(pts[2]["lat"] - DESTINATION["lat"]) < 2e-5
        and pts[2]["alt_amsl"] == DESTINATION["alt_amsl"]
    )

    expect(page.get_by_label("Delivery status")).to_have_text("Planned")
    start = page.get_by_role("button", name="Start delivery")
    expect(start).to_be_disabled()  # the vehicle has no agent connected
    expect(start).to_have_attribute("title", "the vehicle is not connected")
    shot(page, "delivery-planned")

    page.get_by_role("button", name="Cancel delivery").click()
    page.get_by_role("alertdialog").get_by_role("button", name="Cancel delivery").click()
    expect(page.get_by_label("Delivery status")).to_have_text("Cancelled")
    assert gcs.client("admin").get(f"/api/deliveries/{delivery_id}").json()["status"] == "cancelled"
    expect(page.get_by_role("button", name="Cancel delivery")).to_be_hidden()


def test_import_a_qgc_plan_exported_by_the_gcs(login: Login, gcs: SyncGcs, tmp_path: Path) -> None:
    gcs.run(gcs.api.create_vehicle("import-hexa"))
    route = [
        HOME,
        {"lat": 36.38330, "lon": 127.36700, "alt_amsl": 100.0},
        {"lat": 36.38360, "lon": 127.36710, "alt_amsl": 104.0},
        DESTINATION,
    ]
    plan = gcs.client("operator").post("/api/routes/export/plan", json={"points": route})
    assert plan.status_code == 200, plan.text
    path = tmp_path / "route.plan"
    path.write_text(json.dumps(plan.json()))

    page = login("operator")
    page.goto("/#/deliveries/new")
    page.get_by_label("Vehicle", exact=True).select_option(label="import-hexa (offline)")
    page.get_by_label("Import a route (.plan or GeoJSON)").set_input_files(str(path))
    rows = page.get_by_role("table", name="Delivery points").locator("tbody tr[data-point]")
    expect(rows).to_have_count(4)
    for i, p in enumerate(route, start=1):
        expect(page.get_by_label(f"Altitude of point {i} (m AMSL)")).to_have_value(
            f"{p['alt_amsl']:.1f}"
        )
        expect(page.get_by_label(f"Latitude of point {i}")).to_have_value(f"{p['lat']:.7f}")

    bad = tmp_path / "survey.plan"
    survey = {"type": "ComplexItem", "complexItemType": "survey"}
    bad.write_text(
        json.dumps(
            {
                "fileType": "Plan",
                "mission": {
                    "plannedHomePosition": [HOME["lat"], HOME["lon"], 72],
                    "items": [survey],
                },
            }
        )
    )
    page.get_by_label("Import a route (.plan or GeoJSON)").set_input_files(str(bad))
    expect(page.get_by_role("alert").filter(has_text="survey.plan")).to_contain_text(
        "mission item 1: a survey cannot be a delivery route"
    )
    expect(rows).to_have_count(4)  # the route is unchanged


def test_a_viewer_sees_everything_and_can_press_nothing(
    login: Login, shot: Shot, gcs: SyncGcs
) -> None:
    vehicle, _ = gcs.run(gcs.api.create_vehicle("viewer-hexa"))
    parcel = gcs.run(gcs.api.create_parcel())
    r = gcs.client("operator").post(
        "/api/deliveries",
        json={
            "parcel_id": parcel["id"],
            "vehicle_id": vehicle["id"],
            "points": [HOME, {**DESTINATION, "alt_amsl": 84.0}],
        },
    )
    assert r.status_code == 201, r.text
    page = login("viewer")
    nav = page.get_by_role("navigation", name="Screens")
    expect(nav.get_by_role("link", name="Live map")).to_be_visible()
    expect(nav.get_by_role("link", name="New delivery")).to_have_count(0)

    page.get_by_role("link", name="Parcels").click()
    expect(page.get_by_role("table", name="Parcels")).to_be_visible()
    expect(page.get_by_role("form", name="Register a parcel")).to_have_count(0)
    expect(page.get_by_role("button", name=re.compile("^Cancel parcel"))).to_have_count(0)

    page.goto(f"/#/deliveries/{r.json()['id']}")
    expect(page.get_by_role("note")).to_contain_text("viewer")
    for name in ("Start delivery", "Hold", "Resume", "Land now", "Return home", "Abort"):
        expect(page.get_by_role("button", name=name, exact=True)).to_have_count(0)
    page.keyboard.press("h")
    expect(page.get_by_role("alertdialog")).to_have_count(0)
    shot(page, "delivery-viewer")
    # And the API agrees: a viewer's command is refused.
    refused = gcs.client("viewer").post(f"/api/deliveries/{r.json()['id']}/start")
    assert refused.status_code == 403


def test_history_filters_and_opens_a_replay(login: Login, shot: Shot, gcs: SyncGcs) -> None:
    vehicle, _ = gcs.run(gcs.api.create_vehicle("history-hexa"))
    parcel = gcs.run(gcs.api.create_parcel(recipient_name="History Person"))
    r = gcs.client("operator").post(
        "/api/deliveries",
        json={
            "parcel_id": parcel["id"],
            "vehicle_id": vehicle["id"],
            "points": [HOME, DESTINATION],
        },
    )
    delivery_id = r.json()["id"]
    page = login("operator")
    page.get_by_role("link", name="History").click()
    table = page.get_by_role("table", name="Deliveries")
    page.get_by_label("Vehicle", exact=True).select_option(label="history-hexa")
    expect(table.locator("tbody tr")).to_have_count(1)
    expect(table.locator(f"tr[data-delivery='{delivery_id}']")).to_contain_text("Planned")
    page.get_by_label("Status", exact=True).select_option("completed")
    expect(table.locator("tbody tr")).to_have_count(0)
    page.get_by_label("Status", exact=True).select_option("")
    page.get_by_label("From", exact=True).fill("2001-01-01")
    page.get_by_label("To", exact=True).fill("2001-01-02")
    expect(table.locator("tbody tr")).to_have_count(0)
    page.get_by_label("To", exact=True).fill("")
    expect(table.locator("tbody tr")).to_have_count(1)
    shot(page, "history")
    page.get_by_role("link", name=f"Replay delivery {delivery_id}").click()
    expect(page.get_by_role("status", name="Replay position")).to_have_text("no track recorded")
    expect(
        page.get_by_role("group", name="Exports").get_by_role("link", name="Route QGC .plan")
    ).to_have_attribute("href", f"/api/deliveries/{delivery_id}/route.plan")
