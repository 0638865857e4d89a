"""Produce the screenshots the docs embed by flying the demo system in Chromium.

A real GCS on a fresh database, ``skydrop-sim`` with its camera and ``skydrop-agent``
landing by vision on it (the harness of the end-to-end tests, tests/support/system.py,
on free loopback ports), and Debian's Chromium under Playwright (never a downloaded
browser; ``SKYDROP_CHROMIUM`` overrides the path). It logs in, registers parcels, plans a
delivery on the map, starts one, photographs the live map and the delivery view while the
drone lands on the roof marker, lets it come home, photographs the history, and last the
fleet with two more vehicles, one in maintenance, one with a delivery planned::

    python -m scripts.screenshots                 # every screen, into docs/images/ (a few minutes)
    python -m scripts.screenshots --quick --out /tmp/shots   # the screens without a flight

The PNGs are small (a palette is used when a full-colour image would be large), so the
docs can embed them. Needs the built UI (``make web``) and the ``dev`` extra.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from PIL import Image
from playwright.sync_api import Browser, Page, ViewportSize, expect, sync_playwright

from drone_agent.sim.world import DEFAULT_WORLD_PATH, World
from tests.support.services import chromium_path
from tests.support.system import Vehicle
from tests.ui.browser import CHROMIUM_ARGS
from tests.ui.pages import click_map_at, hold_press, log_in
from tests.ui.sync_gcs import SyncGcs, running_gcs

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "docs" / "images"
VIEWPORT: ViewportSize = {"width": 1280, "height": 800}
#: A PNG above this is stored with a 256-colour palette instead.
MAX_BYTES = 250_000
#: The simulator's speed factor: fast enough for a short run, slow enough for the agent
#: and the camera on a small machine.
SPEED = 3.0
FLIGHT_TIMEOUT_S = 420.0


def say(message: str) -> None:
    print(f"[screenshots] {message}", flush=True)


def save(page: Page, out: Path, name: str, full_page: bool = False) -> Path:
    path = out / f"{name}.png"
    page.wait_for_timeout(400)  # let the last frame paint
    page.screenshot(path=str(path), full_page=full_page)
    shrink(path)
    say(
        f"{path.relative_to(REPO) if path.is_relative_to(REPO) else path} ({path.stat().st_size // 1024} KiB)"
    )
    return path


def shrink(path: Path) -> None:
    if path.stat().st_size <= MAX_BYTES:
        return
    with Image.open(path) as image:
        small = image.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    small.save(path, optimize=True)


def wait_for(what: str, check: Callable[[], bool], timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.25)
    raise TimeoutError(f"timed out waiting for {what}")


class Tour:
    """The README's tour, photographed."""

    def __init__(self, gcs: SyncGcs, browser: Browser, out: Path) -> None:
        self.gcs = gcs
        self.browser = browser
        self.out = out
        self.errors: list[str] = []

    def page(self) -> Page:
        context = self.browser.new_context(base_url=self.gcs.url, viewport=VIEWPORT)
        page = context.new_page()
        page.on("pageerror", lambda e: self.errors.append(str(e)))
        page.set_default_timeout(30_000)
        return page

    def api(self, method: str, path: str, **kwargs: Any) -> Any:
        r = self.gcs.client("admin").request(method, path, **kwargs)
        r.raise_for_status()
        return r.json() if r.content else None

    # ------------------------------------------------------------- screens without a flight

    def login_screen(self) -> None:
        page = self.page()
        page.goto("/")
        page.get_by_label("Username").fill("operator")
        save(page, self.out, "login")
        page.context.close()

    def parcels(self) -> None:
        for name, address, kg in (
            ("Ji-woo Park", "Hand-over facility, roof pad 1", 1.2),
            ("Min-jun Kim", "Hand-over facility, roof pad 2", 2.4),
            ("Seo-yeon Choi", "Tower B, roof pad 7", 0.8),
        ):
            self.gcs.run(
                self.gcs.api.create_parcel(
                    recipient_name=name, recipient_address=address, weight_kg=kg
                )
            )
        page = log_in(self.page(), "operator")
        page.get_by_role("link", name="Parcels").click()
        expect(page.get_by_role("table", name="Parcels").locator("tbody tr")).not_to_have_count(0)
        save(page, self.out, "parcels")
        page.context.close()

    def new_delivery(self, vehicle_id: int, home: dict[str, float]) -> None:
        marker = World.load(DEFAULT_WORLD_PATH).marker_geo("destination")
        parcel = self.gcs.run(
            self.gcs.api.create_parcel(recipient_name="Do-yun Lee", weight_kg=1.2)
        )
        page = log_in(self.page(), "operator")
        page.goto(f"/#/deliveries/new?parcel={parcel['id']}")
        page.get_by_label("Vehicle", exact=True).select_option(str(vehicle_id))
        points = page.get_by_role("table", name="Delivery points").locator("tbody tr[data-point]")
        expect(points).to_have_count(1)
        page.get_by_label("Altitude for new points (m AMSL)").fill(str(home["alt_amsl"] + 30))
        click_map_at(page, (home["lat"] + marker.lat) / 2 - 0.0001, (home["lon"] + marker.lon) / 2)
        click_map_at(page, marker.lat, marker.lon)
        expect(points).to_have_count(3)
        page.get_by_label("Altitude of point 3 (m AMSL)").fill(str(marker.alt_amsl))
        page.get_by_label("Altitude of point 3 (m AMSL)").press("Tab")
        save(page, self.out, "new-delivery")
        page.context.close()

    def fleet(self) -> None:
        """The fleet screen as an admin sees it, one vehicle in maintenance (taken last: the
        other screens show the demo's one vehicle)."""
        spare, _ = self.gcs.run(self.gcs.api.create_vehicle("hexa-2"))
        third, _ = self.gcs.run(self.gcs.api.create_vehicle("hexa-3"))
        self.gcs.run(self.gcs.api.create_delivery(vehicle_id=third["id"]))
        self.api(
            "PUT",
            f"/api/vehicles/{spare['id']}/ops-status",
            json={"status": "maintenance", "reason": "propeller swap"},
        )
        page = log_in(self.page(), "admin", self.gcs.process.admin_password)
        page.get_by_role("link", name="Fleet").click()
        rows = page.get_by_role("table", name="Fleet").locator("tbody tr[data-vehicle]")
        expect(rows).to_have_count(3)
        save(page, self.out, "fleet")
        page.context.close()

    # ------------------------------------------------------------- a delivery, flown

    def fly(self, vehicle: Vehicle) -> None:
        delivery = self.gcs.run(self.gcs.api.plan_delivery(vehicle.id))
        delivery_id = delivery["id"]
        operator = log_in(self.page(), "operator")
        operator.goto(f"/#/deliveries/{delivery_id}")
        watcher = log_in(self.page(), "viewer")
        watcher.get_by_role("link", name="Live map").click()
        hold_press(operator, "Start delivery")
        say(f"delivery {delivery_id} started; waiting for the precision landing")

        def state() -> str | None:
            return self.api("GET", f"/api/deliveries/{delivery_id}").get("agent_state")

        wait_for("the precision landing", lambda: state() == "precision_landing", FLIGHT_TIMEOUT_S)
        # Centre the live map on the drone and zoom in to the roof; the marker estimate
        # and a camera snapshot with the detection follow the first sighting.
        watcher.get_by_role("article", name=f"Vehicle {vehicle.name}").click()
        watcher.locator(".leaflet-control-zoom-in").click()
        expect(watcher.locator(".est-icon")).to_be_visible(timeout=20_000)
        snapshot = operator.get_by_label("Camera snapshot").locator("img")
        expect(snapshot).to_be_visible(timeout=20_000)
        watcher.wait_for_timeout(2_000)  # a little lower over the pad
        save(watcher, self.out, "live-map-landing")
        save(operator, self.out, "delivery")
        # What the agent sent: the camera frame with the detection drawn.
        jpeg = self.gcs.client("admin").get(f"/api/vehicles/{vehicle.id}/snapshot.jpg")
        jpeg.raise_for_status()
        path = self.out / "camera-snapshot.jpg"
        path.write_bytes(jpeg.content)
        say(f"{path.name} ({path.stat().st_size // 1024} KiB)")
        say("waiting for the drone to come home")
        wait_for(
            "the delivery to complete",
            lambda: (
                self.api("GET", f"/api/deliveries/{delivery_id}")["status"]
                in ("completed", "returned", "failed", "aborted")
            ),
            FLIGHT_TIMEOUT_S,
        )
        watcher.context.close()

        operator.get_by_role("link", name="History").click()
        row = operator.get_by_role("table", name="Deliveries").locator(
            f"tr[data-delivery='{delivery_id}']"
        )
        expect(row).to_be_visible()
        save(operator, self.out, "history")
        row.get_by_role("link", name=f"Replay delivery {delivery_id}").click()
        expect(
            operator.get_by_role("figure", name="Altitude profile").locator("canvas").first
        ).to_be_visible()
        operator.get_by_label("Replay time").fill("300")
        # The plots are below the map: a tall window shows the whole screen at once.
        operator.set_viewport_size({"width": VIEWPORT["width"], "height": 1560})
        save(operator, self.out, "history-replay")
        operator.context.close()


def run(out: Path, quick: bool, speed: float) -> int:
    chromium = chromium_path()
    if chromium is None:
        print(
            "Chromium not found (apt-get install chromium, or set SKYDROP_CHROMIUM)",
            file=sys.stderr,
        )
        return 2
    out.mkdir(parents=True, exist_ok=True)
    with running_gcs(speed=speed) as gcs, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        try:
            tour = Tour(gcs, browser, out)
            api, system = gcs.api, gcs.system
            vehicle = gcs.run(api.add_vehicle("hexa-1"))
            home = vehicle.home.model_dump()
            if not quick:
                sim = gcs.run(system.start_sim("sim"))
                gcs.run(system.start_agent(vehicle, sim, gcs.process.agent_link_url, name="agent"))
            tour.login_screen()
            tour.parcels()
            tour.new_delivery(vehicle.id, home)
            if not quick:
                gcs.run(api.wait_vehicle_online(vehicle.id))
                try:
                    tour.fly(vehicle)
                except Exception:
                    for process in system.processes:
                        print(f"--- {process.name}:\n{process.tail(40)}", file=sys.stderr)
                    raise
            tour.fleet()
            if tour.errors:
                print(f"uncaught errors in the page: {tour.errors}", file=sys.stderr)
                return 1
        finally:
            browser.close()
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=OUT, help="folder for the PNGs (docs/images)")
    parser.add_argument("--quick", action="store_true", help="only the screens that need no flight")
    parser.add_argument("--speed", type=float, default=SPEED, help="simulator speed factor")
    args = parser.parse_args(argv)
    return run(args.out.resolve(), args.quick, args.speed)


if __name__ == "__main__":
    sys.exit(main())
