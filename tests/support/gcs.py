"""A running GCS for tests: the real app on a real database, with logged-in clients per role.

Used through the root fixtures (``tests/conftest.py``): ``gcs`` and ``make_gcs``.
``Gcs.admin`` / ``.operator`` / ``.viewer`` are httpx clients with a bearer
token; ``.anon`` has none. ``serve`` runs the same app under uvicorn on a
free loopback port, for tests that need a real socket.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import uuid
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from typing import Any, Literal

import httpx
import uvicorn
from fastapi import FastAPI

from gcs_server.api.ws import UVICORN_WS_OPTIONS
from gcs_server.config import Settings
from gcs_server.main import create_app
from gcs_server.models import CommandRecord, Delivery
from gcs_server.runtime import Runtime
from gcs_server.schemas.users import UserCreate
from gcs_server.services import users
from gcs_server.services.audit import SYSTEM
from skydrop_contracts.enums import Role

from .services import free_port

PASSWORD = "correct horse battery"

#: The default simulated world (drone_agent/sim/worlds/default.toml): home pad and roof marker.
HOME = {"lat": 36.38310, "lon": 127.36630, "alt_amsl": 72.0}
DESTINATION = {"lat": 36.3838644, "lon": 127.3672495, "alt_amsl": 84.0}


def sample_points() -> list[dict[str, float]]:
    """A valid three-point route: home pad, a waypoint 30 m up, the roof marker."""
    return [HOME, {"lat": 36.38350, "lon": 127.36680, "alt_amsl": 102.0}, DESTINATION]


def expect(response: httpx.Response, status: int) -> Any:
    """The JSON body, after checking the status (with the body in the failure message)."""
    assert response.status_code == status, (
        f"{response.request.method} {response.request.url}: {response.status_code} {response.text}"
    )
    return response.json() if response.content else None


class RecordingDispatcher:
    """A CommandDispatcher that sends nothing and remembers what it was given (commands stay pending)."""

    def __init__(self) -> None:
        self.sent: list[tuple[CommandRecord, Delivery]] = []

    async def dispatch(self, command: CommandRecord, delivery: Delivery) -> None:
        self.sent.append((command, delivery))


@dataclass
class Gcs:
    app: FastAPI
    settings: Settings
    anon: httpx.AsyncClient
    admin: httpx.AsyncClient = field(init=False)
    operator: httpx.AsyncClient = field(init=False)
    viewer: httpx.AsyncClient = field(init=False)
    _names: itertools.count[int] = field(default_factory=itertools.count)
    #: Names made here carry it, so several GCS processes can share one database (``make_gcs``).
    _tag: str = field(default_factory=lambda: uuid.uuid4().hex[:6])
    _clients: list[httpx.AsyncClient] = field(default_factory=list)

    @property
    def runtime(self) -> Runtime:
        runtime: Runtime = self.app.state.runtime
        return runtime

    def _client(self, headers: dict[str, str] | None = None) -> httpx.AsyncClient:
        client = httpx.AsyncClient(
            transport=httpx.ASGITransport(app=self.app),
            base_url="http://testserver",
            headers=headers,
        )
        self._clients.append(client)
        return client

    async def add_user(
        self, role: Role, username: str | None = None, password: str = PASSWORD
    ) -> str:
        """Create an account directly through the service; returns its username."""
        username = username or f"{role.value}{next(self._names)}-{self._tag}"
        async with self.runtime.sessions() as session:
            data = UserCreate(username=username, password=password, role=role)
            await users.create_user(session, self.runtime.passwords, SYSTEM, data)
        return username

    async def login(self, username: str, password: str = PASSWORD) -> httpx.AsyncClient:
        """A client holding the bearer token of a fresh login (and no cookie)."""
        body = expect(
            await self.anon.post(
                "/api/auth/login", json={"username": username, "password": password}
            ),
            200,
        )
        self.anon.cookies.clear()
        return self._client({"Authorization": f"Bearer {body['access_token']}"})

    async def client_for(self, role: Role) -> httpx.AsyncClient:
        return await self.login(await self.add_user(role))

    async def vehicle(self, **fields: Any) -> tuple[dict[str, Any], str]:
        """Register a vehicle as admin; returns its JSON and agent token."""
        body = {"name": f"hexa-{next(self._names)}-{self._tag}", "home": HOME, **fields}
        registered = expect(await self.admin.post("/api/vehicles", json=body), 201)
        return registered["vehicle"], registered["token"]

    async def parcel(self, **fields: Any) -> dict[str, Any]:
        body = {
            "weight_kg": 1.5,
            "recipient_name": "Ji-woo Park",
            "recipient_phone": "+82 10 1234 5678",
            "recipient_address": "Hand-over facility, roof pad 1",
            **fields,
        }
        return expect(await self.operator.post("/api/parcels", json=body), 201)  # type: ignore[no-any-return]

    async def delivery(
        self, *, points: list[dict[str, float]] | None = None, **fields: Any
    ) -> dict[str, Any]:
        """A planned delivery (a new parcel and vehicle unless ids are given)."""
        if "parcel_id" not in fields:
            fields["parcel_id"] = (await self.parcel())["id"]
        if "vehicle_id" not in fields:
            fields["vehicle_id"] = (await self.vehicle())[0]["id"]
        body = {"points": points or sample_points(), **fields}
        return expect(await self.operator.post("/api/deliveries", json=body), 201)  # type: ignore[no-any-return]

    async def close(self) -> None:
        for client in self._clients:
            await client.aclose()


@contextlib.asynccontextmanager
async def start_gcs(settings: Settings) -> AsyncIterator[Gcs]:
    """Run the app's lifespan around a Gcs with an admin, an operator and a viewer logged in."""
    app = create_app(settings)
    async with app.router.lifespan_context(app):
        gcs = Gcs(app=app, settings=settings, anon=httpx.AsyncClient())
        gcs.anon = gcs._client()
        try:
            gcs.admin = await gcs.client_for(Role.ADMIN)
            gcs.operator = await gcs.client_for(Role.OPERATOR)
            gcs.viewer = await gcs.client_for(Role.VIEWER)
            yield gcs
        finally:
            await gcs.close()


@contextlib.asynccontextmanager
async def serve(app: FastAPI, lifespan: Literal["on", "off"] = "on") -> AsyncIterator[str]:
    """Serve ``app`` with uvicorn on 127.0.0.1:<free port>; yields the base URL.

    ``lifespan="off"`` serves an app whose lifespan already runs (a ``start_gcs`` app).
    """
    port = free_port()
    server = uvicorn.Server(
        uvicorn.Config(
            app,
            host="127.0.0.1",
            port=port,
            log_config=None,
            lifespan=lifespan,
            **UVICORN_WS_OPTIONS,
        )
    )
    task = asyncio.create_task(server.serve())
    try:
        while not server.started:
            if task.done():
                task.result()  # raises the start-up error
                raise RuntimeError("uvicorn exited before it started")
            await asyncio.sleep(0.02)
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        await task
