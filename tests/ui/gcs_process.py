"""A real GCS for browser tests and the UI benchmark: ``skydrop-gcs serve`` as its own
process (started by tests/support/system.py) on a free loopback port and a fresh SQLite
database, with one account per role.

The browser talks to it over real HTTP and WebSocket, exactly as in production; the
built UI (``gcs_web/dist``) is what it serves at ``/``.
"""

from __future__ import annotations

import asyncio
import tempfile
import threading
from collections.abc import Callable, Coroutine, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import httpx

from tests.support.system import Gcs, System

T = TypeVar("T")

REPO = Path(__file__).resolve().parents[2]
WEB_DIST = REPO / "gcs_web" / "dist"
PASSWORDS = {
    "admin": "admin-pass-1234",
    "operator": "operator-pass-1234",
    "viewer": "viewer-pass-1234",
}
#: The default simulated world (drone_agent/sim/worlds/default.toml): home pad and roof marker.
HOME = {"lat": 36.38310, "lon": 127.36630, "alt_amsl": 72.0}
MARKER = {"lat": 36.3838644, "lon": 127.3672495, "alt_amsl": 84.0}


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
class GcsProcess:
    """A running GCS (tests/support/system.py) with sync REST clients per role; ``system``
    and ``run`` start more processes (simulators, agents) beside it."""

    url: str
    system_gcs: Gcs
    system: System
    run: Callable[..., Any]
    _clients: dict[str, httpx.Client] = field(default_factory=dict)

    def client(self, role: str = "admin") -> httpx.Client:
        """A REST client logged in as the account of ``role`` (bearer token)."""
        if role not in self._clients:
            password = self.system_gcs.admin_password if role == "admin" else PASSWORDS[role]
            r = httpx.post(
                f"{self.url}/api/auth/login",
                json={"username": role, "password": password},
                timeout=10,
            )
            r.raise_for_status()
            self._clients[role] = httpx.Client(
                base_url=self.url,
                timeout=10,
                headers={"Authorization": f"Bearer {r.json()['access_token']}"},
            )
        return self._clients[role]

    def vehicle(
        self, name: str, home: dict[str, float] = HOME, **limits: float
    ) -> tuple[dict[str, Any], str]:
        r = self.client("admin").post(
            "/api/vehicles", json={"name": name, "home": home, "limits": limits}
        )
        assert r.status_code == 201, r.text
        body = r.json()
        return body["vehicle"], body["token"]

    def parcel(self, **fields: Any) -> dict[str, Any]:
        body = {
            "weight_kg": 1.2,
            "recipient_name": "Ji-woo Park",
            "recipient_phone": "+82 10 1234 5678",
            "recipient_address": "Hand-over facility, roof pad 1",
            **fields,
        }
        r = self.client("operator").post("/api/parcels", json=body)
        assert r.status_code == 201, r.text
        return r.json()

    def close(self) -> None:
        for c in self._clients.values():
            c.close()


@contextmanager
def running_gcs(settings: dict[str, str] | None = None, speed: float = 1.0) -> Iterator[GcsProcess]:
    """A GCS on a fresh database with the accounts admin, operator and viewer;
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
                loop.run(gcs.call("POST", "/api/users", json=body))
            process = GcsProcess(gcs.url, gcs, system, loop.run)
            try:
                yield process
            finally:
                process.close()
        finally:
            loop.run(system.close())
            loop.close()
