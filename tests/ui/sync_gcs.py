"""A real GCS for browser tests and the UI benchmark: ``skydrop-gcs serve`` as its own
process (started by tests/support/system.py) on a free loopback port and a fresh SQLite
database, with one account per role logged in.

The browser talks to it over real HTTP and WebSocket, exactly as in production; the
built UI (``gcs_web/dist``) is what it serves at ``/``.
"""

from __future__ import annotations

import asyncio
import tempfile
import threading
from collections.abc import Coroutine, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import httpx

from tests.support.gcs_client import GcsClient
from tests.support.system import GcsProcess, System

T = TypeVar("T")

REPO = Path(__file__).resolve().parents[2]
WEB_DIST = REPO / "gcs_web" / "dist"
PASSWORDS = {
    "admin": "admin-pass-1234",
    "operator": "operator-pass-1234",
    "viewer": "viewer-pass-1234",
}


class LoopThread:
    """An asyncio loop on a thread of its own: sync callers (Playwright's sync API, the
    benchmark) drive the async harness through ``run``."""

    def __init__(self) -> None:
        self.loop = asyncio.new_event_loop()
        self._thread = threading.Thread(
            target=self.loop.run_forever, name="ui-harness", daemon=True
        )
        self._thread.start()

    def run(self, coro: Coroutine[Any, Any, T], timeout_s: float = 180) -> T:
        return asyncio.run_coroutine_threadsafe(coro, self.loop).result(timeout_s)

    def close(self) -> None:
        self.loop.call_soon_threadsafe(self.loop.stop)
        self._thread.join(10)


@dataclass
class SyncGcs:
    """A running GCS process (tests/support/system.py) for sync callers.

    ``api`` is its ``GcsClient`` with an admin, an operator and a viewer logged in; its
    coroutines run on the harness's loop through ``run``: ``gcs.run(gcs.api.create_parcel())``.
    ``client(role)`` is a blocking httpx client with the token of ``api``'s client for that
    role, for raw requests; ``system`` starts more processes (simulators, agents) beside it.
    """

    process: GcsProcess
    system: System
    loop: LoopThread
    _clients: dict[str, httpx.Client] = field(default_factory=dict)

    @property
    def url(self) -> str:
        return self.process.url

    @property
    def api(self) -> GcsClient:
        return self.process.api

    def run(self, coro: Coroutine[Any, Any, T]) -> T:
        """Run a coroutine of the harness (``api``, ``system``) to its end on the loop thread."""
        return self.loop.run(coro)

    def client(self, role: str = "admin") -> httpx.Client:
        """A blocking REST client logged in as the account of ``role`` (bearer token)."""
        if role not in self._clients:
            logged_in: httpx.AsyncClient = getattr(self.api, role)
            self._clients[role] = httpx.Client(
                base_url=self.url,
                timeout=10,
                headers={"Authorization": logged_in.headers["Authorization"]},
            )
        return self._clients[role]

    def close(self) -> None:
        for c in self._clients.values():
            c.close()


@contextmanager
def running_gcs(settings: dict[str, str] | None = None, speed: float = 1.0) -> Iterator[SyncGcs]:
    """A GCS on a fresh database with the accounts admin, operator and viewer, logged in;
    ``speed`` is the speed factor of simulators started beside it."""
    if not (WEB_DIST / "index.html").is_file():
        raise RuntimeError(f"{WEB_DIST} is not built: run `make web`")
    loop = LoopThread()
    with tempfile.TemporaryDirectory(prefix="skydrop-ui-") as tmp:
        system = System(Path(tmp), speed=speed)
        try:
            options = {"web_dir": str(WEB_DIST), "login_max_failures": "100", **(settings or {})}
            gcs = loop.run(system.start_gcs(**options))
            for role in ("operator", "viewer"):
                body = {"username": role, "password": PASSWORDS[role], "role": role}
                loop.run(gcs.api.call("POST", "/api/users", json=body))
            gcs.api.operator = loop.run(gcs.api.login("operator", PASSWORDS["operator"]))
            gcs.api.viewer = loop.run(gcs.api.login("viewer", PASSWORDS["viewer"]))
            harness = SyncGcs(gcs, system, loop)
            try:
                yield harness
            finally:
                harness.close()
        finally:
            loop.run(system.close())
            loop.close()
