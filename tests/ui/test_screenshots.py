"""The script that produces the docs' screenshots still drives the UI: in its quick mode
(the screens that need no flight) it writes each PNG, small enough to embed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.ui.browser import chromium_executable
from tests.ui.sync_gcs import REPO

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def test_the_screenshot_script_writes_the_screens_it_promises(tmp_path: Path) -> None:
    chromium_executable()  # skips (or fails in CI) without Chromium
    done = subprocess.run(
        [sys.executable, "-m", "scripts.screenshots", "--quick", "--out", str(tmp_path)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    sizes = {p.name: p.stat().st_size for p in tmp_path.glob("*.png")}
    assert set(sizes) == {"login.png", "parcels.png", "new-delivery.png", "fleet.png"}, sizes
    assert all(2_000 < size <= 300_000 for size in sizes.values()), sizes
    # The same names are what the docs embed.
    embedded = (REPO / "docs" / "operator-guide.md").read_text()
    assert all(f"images/{name}" in embedded for name in sizes), sizes
