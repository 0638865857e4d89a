"""A parcel reaches the dispatch queue from the parcels screen: registered with a
destination pad and a priority (stored so, queued by priority through the API), its pad
and priority shown in the list, both changed on the parcel (a refused priority marked at
its field, "none" taking it out of the queue), and the Dispatch screen lists it.

No vehicle is created: tests/ui/test_dispatch.py counts on the vehicles it makes being
the only free ones. Every parcel made here is cancelled at the end, so that no later plan
meets it in the queue."""

from __future__ import annotations

import re
import uuid
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from playwright.sync_api import Locator, Page, expect

from tests.support.gcs_client import HOME
from tests.ui.pages import log_in, open_screen
from tests.ui.sync_gcs import SyncGcs

pytestmark = pytest.mark.browser


def queue(gcs: SyncGcs) -> list[dict[str, Any]]:
    r = gcs.client("viewer").get("/api/dispatch/queue")
    assert r.status_code == 200, r.text
    entries: list[dict[str, Any]] = r.json()
    return entries


def stored(gcs: SyncGcs, parcel_id: int) -> dict[str, Any]:
    r = gcs.client("viewer").get(f"/api/parcels/{parcel_id}")
    assert r.status_code == 200, r.text
    parcel: dict[str, Any] = r.json()
    return parcel


@pytest.fixture
def made(gcs: SyncGcs) -> Iterator[list[int]]:
    """Ids of the parcels a test makes; each still on the ground is cancelled afterwards."""
    ids: list[int] = []
    yield ids
    for parcel_id in ids:
        gcs.client("operator").post(f"/api/parcels/{parcel_id}/cancel")


def parcel_row(page: Page, code: str) -> Locator:
    return page.get_by_role("table", name="Parcels").locator(f"tr[data-parcel='{code}']")


def search(page: Page, text: str) -> None:
    """Search the parcels and wait until the filtered list has drawn: it replaces the
    table's rows, so an editor opened before then would be wiped with them."""
    with page.expect_response(lambda r: "/api/parcels?" in r.url and f"q={text}" in r.url):
        page.get_by_label("Search parcels").fill(text)
    expect(page.get_by_role("table", name="Parcels")).not_to_have_attribute("aria-busy", "true")


def edit_dispatch(
    page: Page, code: str, pad: str | None = None, priority: str | None = None
) -> Locator:
    """Open the parcel's pad-and-priority editor, set what is given, save; returns the form."""
    parcel_row(page, code).get_by_role("button", name=f"Pad & priority of {code}").click()
    form = page.get_by_role("form", name=f"Pad and priority of {code}")
    if pad is not None:
        form.get_by_label("Destination pad").select_option(label=pad)
    if priority is not None:
        form.get_by_label("Priority").fill(priority)
    form.get_by_role("button", name="Save").click()
    return form


def test_a_parcel_registered_with_a_pad_and_priority_is_queued_and_listed_by_dispatch(
    page: Page, gcs: SyncGcs, made: list[int], shot: Callable[[Page, str], Any]
) -> None:
    prefix = f"pq{uuid.uuid4().hex[:4]}"
    position = {"lat": HOME["lat"] + 0.002, "lon": HOME["lon"], "alt_amsl": HOME["alt_amsl"]}
    r = gcs.client("operator").post(
        "/api/pads", json={"name": f"{prefix}-clinic", "position": position}
    )
    assert r.status_code == 201, r.text
    clinic = r.json()
    # Two parcels queued through the API, one more and one less urgent than the UI's.
    high, low = (
        gcs.run(
            gcs.api.create_parcel(
                recipient_name=f"{prefix} {who}", destination_pad_id=clinic["id"], priority=p
            )
        )
        for who, p in (("High", 10), ("Low", -5))
    )
    made += [high["id"], low["id"]]

    log_in(page, "operator")
    open_screen(page, "Parcels", "#/parcels")
    form = page.get_by_role("form", name="Register a parcel")
    expect(form.get_by_label("Priority")).to_have_value("0")
    expect(form.get_by_label("Destination pad")).to_have_value("")  # none: not queued
    form.get_by_label("Recipient name").fill(f"{prefix} Mine")
    form.get_by_label("Recipient phone").fill("+82 42 123 4567")
    form.get_by_label("Recipient address").fill("Clinic, roof pad")
    form.get_by_label("Weight (kg)").fill("1.2")
    form.get_by_label("Destination pad").select_option(label=clinic["name"])
    form.get_by_label("Priority").fill("3")
    form.get_by_role("button", name="Register parcel").click()
    expect(page.get_by_text("Queued for dispatch to")).to_contain_text(
        f"Queued for dispatch to {clinic['name']}, priority +3."
    )

    # Stored with its pad and priority, and queued between the other two.
    found = gcs.client("viewer").get("/api/parcels", params={"q": f"{prefix} Mine"}).json()
    assert found["total"] == 1
    mine = found["items"][0]
    made.append(mine["id"])
    assert (mine["destination_pad_id"], mine["priority"], mine["status"]) == (
        clinic["id"],
        3,
        "registered",
    )
    entries = queue(gcs)
    priorities = [e["parcel"]["priority"] for e in entries]
    assert priorities == sorted(priorities, reverse=True)
    ours = [e for e in entries if e["parcel"]["id"] in made]
    assert [e["parcel"]["id"] for e in ours] == [high["id"], mine["id"], low["id"]]
    assert {e["pad"]["name"] for e in ours} == {clinic["name"]}

    # The list shows pad and priority; an operator changes them on the parcel.
    search(page, prefix)
    code = mine["tracking_code"]
    row = parcel_row(page, code)
    expect(row.locator("td[data-field=pad]")).to_have_text(clinic["name"])
    expect(row.locator("td[data-field=priority]")).to_have_text("+3")
    editor = edit_dispatch(page, code, priority="101")
    expect(editor.get_by_label("Priority")).to_have_attribute("aria-invalid", "true")
    expect(editor.locator(".field.invalid .error")).to_contain_text("100")
    shot(page, "parcels-dispatch-edit")
    assert stored(gcs, mine["id"])["priority"] == 3
    editor.get_by_label("Priority").fill("20")
    editor.get_by_role("button", name="Save").click()
    expect(editor).to_have_count(0)
    expect(row.locator("td[data-field=priority]")).to_have_text("+20")
    assert stored(gcs, mine["id"])["priority"] == 20
    # "None" takes a parcel out of the queue.
    edit_dispatch(page, low["tracking_code"], pad="None: not queued for dispatch")
    expect(parcel_row(page, low["tracking_code"]).locator("td[data-field=pad]")).to_have_text("—")
    assert stored(gcs, low["id"])["destination_pad_id"] is None
    ours = [e["parcel"]["id"] for e in queue(gcs) if e["parcel"]["id"] in made]
    assert ours == [mine["id"], high["id"]]
    shot(page, "parcels-dispatch")

    # The Dispatch screen lists it first of ours, with its priority and pad.
    open_screen(page, "Dispatch", "#/dispatch")
    table = page.get_by_role("table", name="Dispatch queue")
    listed = table.locator(f"tr[data-parcel='{code}']")
    expect(listed.locator("td[data-field=priority]")).to_have_text("+20")
    expect(listed.locator("td[data-field=pad]")).to_have_text(clinic["name"])
    expect(table.locator(f"tr[data-parcel='{low['tracking_code']}']")).to_have_count(0)
    shown = table.locator("tbody tr[data-parcel]").evaluate_all(
        "rows => rows.map(r => r.dataset.parcel)"
    )
    codes = {high["tracking_code"], code}
    assert [c for c in shown if c in codes] == [code, high["tracking_code"]]


def test_a_viewer_sees_pad_and_priority_and_changes_neither(
    page: Page, gcs: SyncGcs, made: list[int]
) -> None:
    prefix = f"pq{uuid.uuid4().hex[:4]}"
    position = {"lat": HOME["lat"] - 0.002, "lon": HOME["lon"], "alt_amsl": HOME["alt_amsl"]}
    r = gcs.client("operator").post(
        "/api/pads", json={"name": f"{prefix}-quay", "position": position}
    )
    assert r.status_code == 201, r.text
    quay = r.json()
    parcel = gcs.run(
        gcs.api.create_parcel(
            recipient_name=f"{prefix} Viewer", destination_pad_id=quay["id"], priority=-7
        )
    )
    made.append(parcel["id"])

    log_in(page, "viewer")
    open_screen(page, "Parcels", "#/parcels")
    search(page, prefix)
    row = parcel_row(page, parcel["tracking_code"])
    expect(row.locator("td[data-field=pad]")).to_have_text(quay["name"])
    expect(row.locator("td[data-field=priority]")).to_have_text("-7")
    expect(page.get_by_role("button", name=re.compile(r"^Pad & priority"))).to_have_count(0)
