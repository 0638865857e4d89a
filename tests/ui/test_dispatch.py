"""The dispatch screen against a real GCS process: the queue (priority, then age), a plan
that names each parcel's vehicle with the reason and each parcel left over with its
reason, Apply creating exactly the deliveries the operator kept (checked through the
API), a refusal (a vehicle put into maintenance since the plan) creating none, the
destination pads and their form; a viewer sees the queue and presses nothing.

Each test flies in an area of its own, kilometres from the other tests' vehicles at the
simulated world's home pad, so that no other vehicle is nearer or able to reach."""

from __future__ import annotations

import re
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import pytest
from playwright.sync_api import Locator, Page, expect

from skydrop_contracts.geo import LocalProjection
from tests.support.gcs_client import HOME
from tests.ui.pages import log_in
from tests.ui.sync_gcs import SyncGcs

pytestmark = pytest.mark.browser

#: The test vehicles' payload: a parcel over it is one no vehicle here carries.
PAYLOAD_KG = 3.0


def at(north_m: float, east_m: float, alt: float = HOME["alt_amsl"]) -> dict[str, float]:
    """A position north and east of the simulated world's home pad."""
    lat, lon = LocalProjection(HOME["lat"], HOME["lon"]).reproject(north_m, east_m)
    return {"lat": lat, "lon": lon, "alt_amsl": alt}


@dataclass
class Area:
    """Vehicles, pads and parcels of one test, named ``<prefix>-…``."""

    gcs: SyncGcs
    prefix: str
    north_m: float
    east_m: float

    def name(self, short: str) -> str:
        return f"{self.prefix}-{short}"

    def vehicle(self, short: str, north_m: float, east_m: float) -> dict[str, Any]:
        home = at(self.north_m + north_m, self.east_m + east_m)
        vehicle, _ = self.gcs.run(
            self.gcs.api.create_vehicle(
                self.name(short), home=home, limits={"max_payload_kg": PAYLOAD_KG}
            )
        )
        return vehicle

    def pad(self, short: str, north_m: float, east_m: float, **fields: Any) -> dict[str, Any]:
        position = at(self.north_m + north_m, self.east_m + east_m, HOME["alt_amsl"] + 8)
        r = self.gcs.client("operator").post(
            "/api/pads", json={"name": self.name(short), "position": position, **fields}
        )
        assert r.status_code == 201, r.text
        return r.json()

    def parcel(self, pad: dict[str, Any], weight_kg: float, priority: int = 0) -> dict[str, Any]:
        return self.gcs.run(
            self.gcs.api.create_parcel(
                destination_pad_id=pad["id"], weight_kg=weight_kg, priority=priority
            )
        )


def area(gcs: SyncGcs, north_m: float, east_m: float) -> Area:
    return Area(gcs, f"dp{uuid.uuid4().hex[:4]}", north_m, east_m)


def queued_ids(gcs: SyncGcs) -> list[int]:
    r = gcs.client("viewer").get("/api/dispatch/queue")
    assert r.status_code == 200, r.text
    return [q["parcel"]["id"] for q in r.json()]


def api_plan(gcs: SyncGcs) -> dict[str, Any]:
    """The plan the GCS makes now (nothing is created): the same the screen was given."""
    r = gcs.client("operator").post("/api/dispatch/plan", json={})
    assert r.status_code == 200, r.text
    plan: dict[str, Any] = r.json()
    return plan


def set_ops(gcs: SyncGcs, vehicle_id: int, status: str, reason: str = "") -> None:
    r = gcs.client("admin").put(
        f"/api/vehicles/{vehicle_id}/ops-status", json={"status": status, "reason": reason}
    )
    assert r.status_code == 200, r.text


def open_dispatch(page: Page) -> Locator:
    """The dispatch screen from the nav; returns the queue table."""
    page.get_by_role("navigation", name="Screens").get_by_role("link", name="Dispatch").click()
    expect(page).to_have_url(re.compile(r"#/dispatch$"))
    return page.get_by_role("table", name="Dispatch queue")


def proposed(page: Page, code: str) -> Locator:
    return page.get_by_role("table", name="Proposed deliveries").locator(
        f"tr[data-parcel='{code}']"
    )


def not_placed(page: Page, code: str) -> Locator:
    """The reason's entry of the parcels not placed that lists ``code``."""
    return (
        page.get_by_role("list", name="Parcels not placed")
        .locator("li[data-reason]")
        .filter(has=page.locator(f"[data-parcel='{code}']"))
    )


def plan_on_screen(page: Page) -> None:
    page.get_by_role("button", name="Plan", exact=True).click()
    expect(page.get_by_role("region", name="Proposal")).to_be_visible()


def test_the_queue_is_planned_with_reasons_and_apply_creates_the_deliveries(
    page: Page, gcs: SyncGcs, shot: Callable[[Page, str], Any]
) -> None:
    w = area(gcs, 3000.0, 0.0)
    alpha = w.vehicle("alpha", 0.0, 0.0)
    bravo = w.vehicle("bravo", 0.0, 400.0)
    clinic = w.pad("clinic", 100.0, 0.0)  # 100 m from alpha's home
    depot = w.pad("depot", 0.0, 500.0, has_marker=False)  # 100 m from bravo's
    farm = w.pad("farm", 60_000.0, 0.0)  # beyond any battery
    light = w.parcel(depot, 2.0)
    heavy = w.parcel(clinic, 4.5)
    far = w.parcel(farm, 1.0)
    urgent = w.parcel(clinic, 1.0, priority=5)
    mine = [urgent, light, heavy, far]
    codes = {p["id"]: p["tracking_code"] for p in mine}

    log_in(page, "operator")
    queue = open_dispatch(page)
    # Most urgent first, then oldest; each with its priority, weight and pad.
    for p in mine:
        expect(queue.locator(f"tr[data-parcel='{p['tracking_code']}']")).to_be_visible()
    shown = queue.locator("tbody tr[data-parcel]").evaluate_all(
        "rows => rows.map(r => r.dataset.parcel)"
    )
    assert [c for c in shown if c in codes.values()] == [p["tracking_code"] for p in mine]
    row = queue.locator(f"tr[data-parcel='{urgent['tracking_code']}']")
    expect(row.locator("td[data-field=priority]")).to_have_text("+5")
    expect(row.locator("td[data-field=weight]")).to_have_text("1 kg")
    expect(row.locator("td[data-field=pad]")).to_have_text(w.name("clinic"))
    expect(row.locator("td[data-field=age]")).to_have_text(re.compile(r"^(just now|\d+ min)$"))
    pads = page.get_by_role("table", name="Destination pads")
    expect(pads.locator(f"tr[data-pad='{w.name('depot')}']")).to_contain_text(
        "no marker: by position"
    )

    plan_on_screen(page)
    # Each parcel to the vehicle nearest its pad, with the reason and the route.
    first = proposed(page, urgent["tracking_code"])
    expect(first.locator("td[data-field=vehicle]")).to_have_text(w.name("alpha"))
    expect(first.locator("td[data-field=why]")).to_contain_text("nearest free vehicle of 2 able")
    expect(first.locator("td[data-field=why] li")).to_have_text(
        [
            f"100 m from its home pad to {w.name('clinic')}",
            re.compile(r"^round trip [\d.]+ min of [\d.]+ min usable$"),
            f"carries {PAYLOAD_KG:g} kg",
        ]
    )
    expect(first.locator("td[data-field=route]")).to_have_text(
        re.compile(r"^100 m at 110 m AMSL · round trip \d+:\d\d of \d+:\d\d usable$")
    )
    second = proposed(page, light["tracking_code"])
    expect(second.locator("td[data-field=vehicle]")).to_have_text(w.name("bravo"))
    expect(second.locator("td[data-field=why]")).to_contain_text("nearest free vehicle of 1 able")
    expect(second.locator("td[data-field=why] li").first).to_have_text(
        f"100 m from its home pad to {w.name('depot')}"
    )
    # The parcels left over, each with the planner's reason.
    expect(not_placed(page, heavy["tracking_code"]).locator(".reason")).to_have_text(
        f"4.5 kg is more than any available vehicle carries (at most {PAYLOAD_KG:g} kg)"
    )
    expect(not_placed(page, far["tracking_code"]).locator(".reason")).to_have_text(
        re.compile(
            rf"^no vehicle's battery reaches {w.name('farm')} and back: the best, "
            rf"{w.name('alpha')}, needs [\d.]+ min and has [\d.]+ min with the reserve kept$"
        )
    )
    plan = api_plan(gcs)
    assert {a["parcel_id"]: a["vehicle_id"] for a in plan["assignments"]} == {
        urgent["id"]: alpha["id"],
        light["id"]: bravo["id"],
    }
    shot(page, "dispatch-plan")

    apply = page.get_by_role("button", name="Apply: create 2 deliveries")
    apply.click()
    created = page.get_by_role("list", name="Created deliveries").get_by_role("link")
    expect(created).to_have_count(2)
    expect(page.get_by_role("region", name="Proposal")).to_be_hidden()
    ids = [int(t.removeprefix("Delivery #")) for t in created.all_inner_texts()]
    # The deliveries exist as planned, in the proposal's order; their parcels left the queue.
    for delivery_id, parcel, vehicle, pad in zip(
        ids, (urgent, light), (alpha, bravo), (clinic, depot), strict=True
    ):
        d = gcs.client("viewer").get(f"/api/deliveries/{delivery_id}").json()
        assert (d["parcel_id"], d["vehicle_id"], d["status"]) == (
            parcel["id"],
            vehicle["id"],
            "planned",
        )
        assert d["points"][-1] == pad["position"]
        assert d["landing"]["use_vision"] is pad["has_marker"]
    left = queued_ids(gcs)
    assert urgent["id"] not in left and light["id"] not in left
    assert heavy["id"] in left and far["id"] in left
    expect(queue.locator(f"tr[data-parcel='{urgent['tracking_code']}']")).to_have_count(0)
    expect(queue.locator(f"tr[data-parcel='{heavy['tracking_code']}']")).to_be_visible()

    created.first.click()
    expect(page).to_have_url(re.compile(rf"#/deliveries/{ids[0]}$"))


def test_apply_sends_only_what_was_kept_and_a_refusal_creates_nothing(
    page: Page, gcs: SyncGcs
) -> None:
    w = area(gcs, 0.0, 30_000.0)
    charlie = w.vehicle("charlie", 0.0, 0.0)
    delta = w.vehicle("delta", 0.0, 300.0)
    library = w.pad("library", 50.0, 0.0)
    school = w.pad("school", 50.0, 300.0)
    books = w.parcel(library, 1.0, priority=3)
    lunch = w.parcel(school, 1.0, priority=3)

    log_in(page, "operator")
    open_dispatch(page)
    plan_on_screen(page)
    expect(proposed(page, books["tracking_code"]).locator("td[data-field=vehicle]")).to_have_text(
        w.name("charlie")
    )
    expect(proposed(page, lunch["tracking_code"]).locator("td[data-field=vehicle]")).to_have_text(
        w.name("delta")
    )
    page.get_by_label(f"Apply {lunch['tracking_code']}").uncheck()
    apply = page.get_by_role("button", name="Apply: create 1 delivery")

    # An admin takes charlie out meanwhile: the GCS refuses, nothing is created.
    set_ops(gcs, charlie["id"], "maintenance", "motor 3 hot")
    try:
        apply.click()
        refused = page.get_by_role("alert", name="Apply refused")
        expect(refused).to_contain_text("No delivery was created")
        expect(refused).to_contain_text(
            f"vehicle {w.name('charlie')!r} is in maintenance (motor 3 hot); plan again"
        )
        assert {books["id"], lunch["id"]} <= set(queued_ids(gcs))
    finally:
        set_ops(gcs, charlie["id"], "available")

    # The same proposal applied again: only the parcel kept gets a delivery.
    apply.click()
    created = page.get_by_role("list", name="Created deliveries").get_by_role("link")
    expect(created).to_have_count(1)
    expect(page.get_by_role("list", name="Created deliveries")).to_contain_text(
        f"{books['tracking_code']} on {w.name('charlie')}"
    )
    delivery_id = int(created.inner_text().removeprefix("Delivery #"))
    d = gcs.client("viewer").get(f"/api/deliveries/{delivery_id}").json()
    assert (d["parcel_id"], d["vehicle_id"]) == (books["id"], charlie["id"])
    left = queued_ids(gcs)
    assert books["id"] not in left and lunch["id"] in left
    fleet = {e["vehicle"]["id"]: e for e in gcs.client("viewer").get("/api/fleet").json()}
    assert fleet[delta["id"]]["delivery"] is None


def test_pads_are_added_with_errors_at_their_fields_and_a_viewer_presses_nothing(
    new_page: Callable[[], Page], gcs: SyncGcs
) -> None:
    w = area(gcs, -3000.0, 0.0)
    page = log_in(new_page(), "operator")
    open_dispatch(page)
    form = page.get_by_role("form", name="Add a destination pad")
    form.get_by_label("Pad name").fill(w.name("harbour"))
    form.get_by_label("Longitude (°)").fill("127.3663")
    form.get_by_label("Altitude AMSL (m)").fill("12")
    form.get_by_role("button", name="Add pad").click()
    latitude = form.get_by_label("Latitude (°)")
    expect(latitude).to_have_attribute("aria-invalid", "true")

    latitude.fill("36.356")
    form.get_by_label("H marker on the pad").uncheck()
    form.get_by_role("button", name="Add pad").click()
    expect(page.get_by_role("status", name="Dispatch notice")).to_have_text(
        f"Registered pad {w.name('harbour')}."
    )
    pads = page.get_by_role("table", name="Destination pads")
    expect(pads.locator(f"tr[data-pad='{w.name('harbour')}']")).to_contain_text(
        "no marker: by position"
    )
    stored = {p["name"]: p for p in gcs.client("viewer").get("/api/pads").json()}
    harbour = stored[w.name("harbour")]
    assert harbour["position"] == {"lat": 36.356, "lon": 127.3663, "alt_amsl": 12.0}
    assert harbour["has_marker"] is False

    # The same name again: the GCS's refusal is shown above the form.
    form.get_by_label("Pad name").fill(w.name("harbour").upper())
    form.get_by_label("Latitude (°)").fill("36.357")
    form.get_by_label("Longitude (°)").fill("127.3663")
    form.get_by_label("Altitude AMSL (m)").fill("12")
    form.get_by_role("button", name="Add pad").click()
    expect(page.get_by_role("region", name="Destination pads").get_by_role("alert")).to_have_text(
        f"a pad named {w.name('harbour').upper()!r} exists (id {harbour['id']})"
    )

    # A viewer sees the queue and the pads, and neither plans, applies nor adds a pad.
    w.parcel(w.pad("quay", 0.0, 0.0), 1.0)
    viewer = log_in(new_page(), "viewer")
    open_dispatch(viewer)
    expect(viewer.get_by_role("note")).to_contain_text("viewer")
    expect(viewer.get_by_role("table", name="Destination pads")).to_contain_text(w.name("harbour"))
    expect(viewer.get_by_role("table", name="Dispatch queue")).to_contain_text(w.name("quay"))
    expect(viewer.get_by_role("button", name="Plan", exact=True)).to_have_count(0)
    expect(viewer.get_by_role("form", name="Add a destination pad")).to_have_count(0)
    assert gcs.client("viewer").post("/api/dispatch/plan", json={}).status_code == 403
