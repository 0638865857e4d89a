"""Debian's Chromium under Playwright, never a downloaded browser."""

from __future__ import annotations

from tests.support.services import chromium_path, service_missing

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def chromium_executable() -> str:
    path = chromium_path()
    if path is None:
        service_missing(
            "Chromium not installed (apt-get install chromium) or SKYDROP_CHROMIUM not set"
        )
    return path
