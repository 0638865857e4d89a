"""The operator's whole day in the browser against real processes: the GCS, the
simulator and the agent (tests/support/system.py). Log in, register a parcel, plan the
delivery by clicking the map, start it, watch the vehicle move and the panel follow,
Hold (read back over MAVLink from the simulated autopilot), Resume, let it complete, find
it in History with its plots; meanwhile a viewer on the same delivery can press nothing."""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Page, expect

from drone_agent.sim.world import DEFAULT_WORLD_PATH, World
from tests.support.system import Vehicle
from tests.ui.conftest import ARTIFACTS
from tests.ui.mavlink_watch import ModeWatch
from tests.ui.pages import click_map_at, hold_press, log_in
from tests.ui.sync_gcs import SyncGcs

pytestmark = [pytest.mark.browser, pytest.mark.e2e, pytest.mark.slow]

Shot = Callable[[Page, str], Path]


@pytest.fixture
def flying_system(
    request: pytest.FixtureRequest, gcs: SyncGcs
) -> Iterator[tuple[Vehicle, ModeWatch]]:
    """A vehicle with a simulator and an agent, online; the MAVLink mode of its autopilot.
    On a failure the processes' logs are printed (pytest shows them with the failure)."""
    api, system = gcs.api, gcs.system
    vehicle = gcs.run(api.add_vehicle("e2e-hexa"))
    sim = gcs.run(system.start_sim("e2e-sim"))
    assert sim.gcs_port is not None
    watch = ModeWatch(sim.gcs_port)
    gcs.run(system.start_agent(vehicle, sim, gcs.process.agent_link_url, name="e2e-agent"))
    gcs.run(api.wait_vehicle_online(vehicle.id))
    yield vehicle, watch
    watch.close()
    report = getattr(request.node, "report_call", None)
    if report is not None and report.failed:
        print(f"MAVLink modes seen: {watch.seen}")
        for process in system.processes:
            print(f"--- {process.name} ({process.log_path}):\n{process.tail(80)}")


def test_operator_flies_a_delivery_end_to_end(
    new_page: Callable[[], Page],
    shot: Shot,
    gcs: SyncGcs,
    flying_system: tuple[Vehicle, ModeWatch],
) -> None:
    vehicle, watch = flying_system
    home = vehicle.home
    marker = World.load(DEFAULT_WORLD_PATH).marker_geo("destination")
    page = log_in(new_page(), "operator")

    # Register the parcel, then plan its delivery by clicking the map.
    page.get_by_role("link", name="Parcels").click()
    form = page.get_by_role("form", name="Register a parcel")
    form.get_by_label("Recipient name").fill("Seo-yeon Choi")
    form.get_by_label("Recipient phone").fill("+82 42 123 4567")
    form.get_by_label("Recipient address").fill("Hand-over facility, roof marker")
    form.get_by_label("Weight (kg)").fill("1.8")
    form.get_by_role("button", name="Register parcel").click()
    page.get_by_role("link", name="Plan its delivery").click()
    page.get_by_label("Vehicle", exact=True).select_option(str(vehicle.id))
    points = page.get_by_role("table", name="Delivery points").locator("tbody tr[data-point]")
    expect(points).to_have_count(1)  # the vehicle's home pad
    page.get_by_label("Altitude for new points (m AMSL)").fill(str(home.alt_amsl + 30))
    click_map_at(page, (home.lat + marker.lat) / 2 - 0.0001, (home.lon + marker.lon) / 2)
    click_map_at(page, marker.lat, marker.lon)
    expect(points).to_have_count(3)
    page.get_by_label("Altitude of point 3 (m AMSL)").fill(str(marker.alt_amsl))
    page.get_by_label("Altitude of point 3 (m AMSL)").press("Tab")
    # The simulator runs without its camera here, so the agent lands on the point by
    # position (some decimetres off): allow the drop at up to 2 m from the marker.
    page.get_by_text("Landing settings").click()
    page.get_by_label("Drop tolerance (m from the marker)").fill("2")
    shot(page, "e2e-new-delivery")
    page.get_by_role("button", name="Save delivery").click()
    expect(page).to_have_url(re.compile(r"#/deliveries/\d+$"))
    delivery_id = int(page.url.rsplit("/", 1)[1])
    landing = gcs.client("admin").get(f"/api/deliveries/{delivery_id}").json()["landing"]
    assert landing["drop_tolerance_m"] == 2 and landing["use_vision"] is True

    # A viewer watches the same delivery and can press nothing.
    viewer = log_in(new_page(), "viewer")
    viewer.goto(f"/#/deliveries/{delivery_id}")
    expect(viewer.get_by_role("note")).to_contain_text("viewer")

    # Start: hold the button; the vehicle takes off and the panel follows.
    hold_press(page, "Start delivery")
    log = page.get_by_role("log", name="Command results")
    expect(log.locator("[data-action=start]").first).to_have_attribute(
        "data-status", "succeeded", timeout=30_000
    )
    state = page.get_by_label("Agent state")
    expect(state).to_have_text("Enroute", timeout=60_000)
    card = page.get_by_role("article", name=f"Vehicle {vehicle.name}")
    expect(card.locator("dd[data-field=armed]")).to_have_text("yes")
    expect(card.locator("dd[data-field=inair]")).to_have_text("yes")
    expect(card.locator("dd[data-field=mode]")).to_have_text("MISSION")
    arrow = page.locator(f".veh-icon[title='{vehicle.name}']")
    before = arrow.evaluate("el => el.style.transform")
    page.wait_for_timeout(800)
    assert arrow.evaluate("el => el.style.transform") != before, (
        "the vehicle does not move on the map"
    )
    alt = float(card.locator("dd[data-field=amsl]").inner_text().split()[0])
    assert alt > home.alt_amsl + 5, alt
    shot(page, "e2e-delivery-enroute")

    # Hold: held button, real result, and the autopilot is in PX4 Hold (AUTO.LOITER).
    hold_press(page, "Hold")
    expect(log.locator("[data-action=hold]").first).to_have_attribute(
        "data-status", "succeeded", timeout=20_000
    )
    watch.wait_for("HOLD", 10)
    expect(state).to_have_text("Hold")
    expect(viewer.get_by_label("Agent state")).to_have_text("Hold")
    for name in ("Start delivery", "Hold", "Resume", "Land now", "Return home", "Abort"):
        expect(viewer.get_by_role("button", name=name, exact=True)).to_have_count(0)
    viewer.keyboard.press("r")
    expect(viewer.get_by_role("alertdialog")).to_have_count(0)
    shot(viewer, "e2e-delivery-viewer-hold")
    shot(page, "e2e-delivery-hold")

    # The live map shows the holding vehicle with its active route.
    viewer.get_by_role("link", name="Live map").click()
    destination = viewer.locator(f"[title^='{vehicle.name} · Point 3 (destination)']")
    expect(destination).to_be_visible()
    expect(
        viewer.get_by_role("article", name=f"Vehicle {vehicle.name}").locator(
            "dd[data-field=agent]"
        )
    ).to_have_text("Hold")
    shot(viewer, "e2e-live-map")

    # Resume by keyboard: the shortcut asks first, the same key again confirms.
    page.locator("body").press("r")
    expect(page.get_by_role("alertdialog")).to_contain_text("Resume")
    page.keyboard.press("r")
    expect(log.locator("[data-action=resume]").first).to_have_attribute(
        "data-status", "succeeded", timeout=20_000
    )
    watch.wait_for("MISSION", 10)

    # Let it deliver and come back.
    expect(page.get_by_label("Delivery status")).to_have_text("Completed", timeout=150_000)
    timeline = page.get_by_role("list", name="Delivery timeline")
    expect(timeline.locator("li[data-kind=parcel_released]")).to_have_count(1)
    shot(page, "e2e-delivery-completed")

    # History: the delivery with its replay and plots.
    page.get_by_role("link", name="History").click()
    row = page.get_by_role("table", name="Deliveries").locator(f"tr[data-delivery='{delivery_id}']")
    expect(row).to_contain_text("Completed")
    row.get_by_role("link", name=f"Replay delivery {delivery_id}").click()
    expect(
        page.get_by_role("figure", name="Altitude profile").locator("canvas").first
    ).to_be_visible()
    expect(page.get_by_role("img", name=re.compile("3-D trajectory"))).to_be_visible()
    page.get_by_label("Replay time").fill("300")
    expect(page.get_by_role("status", name="Replay position")).to_contain_text("AMSL")
    shot(page, "e2e-history-replay")
    plots = page.locator(".plots")
    plots.scroll_into_view_if_needed()
    plots.screenshot(path=str(ARTIFACTS / "e2e-history-plots.png"))
