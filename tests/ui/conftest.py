"""Fixtures of the browser tests: one real GCS process and one Chromium for the
whole tests/ui package (torn down after it: sync Playwright keeps an event loop
running in the thread, which would break the async tests that run after it),
a fresh page per test, logged in as the role the test asks for."""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Browser, Page, Playwright, expect, sync_playwright

from tests.ui.browser import CHROMIUM_ARGS, chromium_executable
from tests.ui.pages import log_in
from tests.ui.sync_gcs import REPO, SyncGcs, running_gcs

ARTIFACTS = REPO / "test-artifacts" / "ui"
# A shared 2-core machine can stall a page for seconds; waits are generous, never sleeps.
expect.set_options(timeout=15_000)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]):  # type: ignore[no-untyped-def]
    """Keep each phase's report on the test item, so fixtures can tell a failure."""
    report = yield
    setattr(item, f"report_{report.when}", report)
    return report


#: Speed factor of the simulators the end-to-end test starts beside the GCS.
SIM_SPEED = 3.0


@pytest.fixture(scope="package")
def gcs() -> Iterator[SyncGcs]:
    with running_gcs(speed=SIM_SPEED) as server:
        yield server


@pytest.fixture(scope="package")
def playwright() -> Iterator[Playwright]:
    with sync_playwright() as p:
        yield p


@pytest.fixture(scope="package")
def browser(playwright: Playwright) -> Iterator[Browser]:
    b = playwright.chromium.launch(executable_path=chromium_executable(), args=CHROMIUM_ARGS)
    yield b
    b.close()


@pytest.fixture
def new_page(browser: Browser, gcs: SyncGcs) -> Iterator[Callable[[], Page]]:
    """Pages in fresh browser contexts (separate sessions); none may raise an uncaught error."""
    contexts = []
    errors: list[str] = []

    def make() -> Page:
        context = browser.new_context(base_url=gcs.url, viewport={"width": 1440, "height": 900})
        contexts.append(context)
        p = context.new_page()
        p.on("pageerror", lambda e: errors.append(str(e)))
        p.set_default_timeout(20_000)
        return p

    yield make
    for context in contexts:
        context.close()
    assert not errors, f"uncaught errors in the page: {errors}"


@pytest.fixture
def page(new_page: Callable[[], Page]) -> Page:
    return new_page()


@pytest.fixture
def login(page: Page) -> Callable[[str], Page]:
    return lambda role: log_in(page, role)


@pytest.fixture
def shot() -> Callable[[Page, str], Path]:
    """Save a screenshot of the page as a test artefact."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)

    def take(page: Page, name: str) -> Path:
        path = ARTIFACTS / f"{re.sub(r'[^a-z0-9_-]+', '-', name.lower())}.png"
        page.screenshot(path=str(path), full_page=True)
        return path

    return take
