"""How the browser tests drive the UI, as an operator would: log in, click the map at
a position (found with the pointer's coordinate readout), drag a marker, press and hold a
button."""

from __future__ import annotations

import re

from playwright.sync_api import Locator, Page, expect

from tests.ui.sync_gcs import PASSWORDS


def log_in(page: Page, role: str, password: str | None = None) -> Page:
    """Log in as the account named after ``role`` (the admin's password is the process's own)."""
    page.goto("/")
    page.get_by_label("Username").fill(role)
    page.get_by_label("Password").fill(password or PASSWORDS[role])
    page.get_by_role("button", name="Log in").click()
    expect(page.get_by_role("status", name="Live stream")).to_have_text("live")
    return page


def pointer_latlon(page: Page, x: float, y: float) -> tuple[float, float]:
    """Hover (x, y) and read the map's coordinate readout."""
    page.mouse.move(x, y)
    text = page.get_by_label("Pointer coordinates").inner_text().strip()
    m = re.fullmatch(r"([\d.]+)° ([NS])\s+([\d.]+)° ([EW])", text)
    assert m, text
    return float(m[1]) * (1 if m[2] == "N" else -1), float(m[3]) * (1 if m[4] == "E" else -1)


def map_xy(page: Page, lat: float, lon: float, map_name: str = "Route map") -> tuple[float, float]:
    """The pixel where (lat, lon) is drawn: two readout probes give the pixel scale (linear
    over a few hundred metres)."""
    box = page.get_by_role("application", name=re.compile(map_name)).bounding_box()
    assert box
    x0, y0 = box["x"] + box["width"] * 0.3, box["y"] + box["height"] * 0.3
    x1, y1 = box["x"] + box["width"] * 0.7, box["y"] + box["height"] * 0.7
    lat0, lon0 = pointer_latlon(page, x0, y0)
    lat1, lon1 = pointer_latlon(page, x1, y1)
    x = x0 + (lon - lon0) / (lon1 - lon0) * (x1 - x0)
    y = y0 + (lat - lat0) / (lat1 - lat0) * (y1 - y0)
    return x, y


def click_map_at(page: Page, lat: float, lon: float, map_name: str = "Route map") -> None:
    """Click the map where (lat, lon) is drawn."""
    page.mouse.click(*map_xy(page, lat, lon, map_name))


def drag_to(page: Page, handle: Locator, x: float, y: float) -> None:
    """Drag ``handle`` (a draggable map marker) with the mouse and drop it at pixel (x, y)."""
    box = handle.bounding_box()
    assert box
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    page.mouse.move(x, y, steps=8)
    page.mouse.up()


def hold_press(page: Page, name: str, seconds: float = 1.8) -> None:
    """Press and hold a hold-to-confirm button for ``seconds``."""
    button = page.get_by_role("button", name=name, exact=True)
    expect(button).to_be_enabled(timeout=30_000)
    box = button.bounding_box()
    assert box
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    page.wait_for_timeout(seconds * 1000)
    page.mouse.up()


def open_screen(page: Page, label: str, hash_: str) -> Page:
    """Open a screen from the nav by its link's ``label`` and wait for its address."""
    page.get_by_role("navigation", name="Screens").get_by_role("link", name=label).click()
    expect(page).to_have_url(re.compile(rf"{re.escape(hash_)}$"))
    return page
