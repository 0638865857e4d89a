"""A running GCS for tests: the real app on a real database, with logged-in clients per role.

Used through the root fixtures (``tests/conftest.py``): ``gcs`` and ``make_gcs``. ``Gcs`` is
the shared ``GcsClient`` (``tests/support/gcs_client.py``: ``.admin`` / ``.operator`` /
``.viewer`` httpx clients with a bearer token, ``.anon`` with none, and the REST helpers)
over the app's ASGI transport. ``serve`` runs the same app under uvicorn on a free loopback
port, for tests that need a real socket.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator
from typing import Literal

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
from gcs_server.services.dispatch import FenceChange
from skydrop_contracts.enums import Role

from .gcs_client import PASSWORD, GcsClient
from .services import free_port


class RecordingDispatcher:
    """A CommandDispatcher that sends nothing and remembers what it was given (commands stay pending)."""

    def __init__(self) -> None:
        self.sent: list[tuple[CommandRecord, Delivery]] = []
        self.fence_changes: list[FenceChange] = []

    async def dispatch(self, command: CommandRecord, delivery: Delivery) -> None:
        self.sent.append((command, delivery))

    async def fences_changed(self, changes: list[FenceChange]) -> None:
        self.fence_changes.extend(changes)


class Gcs(GcsClient):
    """The app in-process: ``GcsClient`` over its ASGI transport, with the app's runtime at hand."""

    def __init__(self, app: FastAPI, settings: Settings) -> None:
        super().__init__("http://testserver", transport=httpx.ASGITransport(app=app))
        self.app = app
        self.settings = settings

    @property
    def runtime(self) -> Runtime:
        runtime: Runtime = self.app.state.runtime
        return runtime

    async def add_user(
        self, role: Role, username: str | None = None, password: str = PASSWORD
    ) -> str:
        """Create an account directly through the service; returns its username."""
        username = username or self.unique_name(role.value)
        async with self.runtime.sessions() as session:
            data = UserCreate(username=username, password=password, role=role)
            await users.create_user(session, self.runtime.passwords, SYSTEM, data)
        return username

    async def client_for(self, role: Role) -> httpx.AsyncClient:
        return await self.login(await self.add_user(role))


@contextlib.asynccontextmanager
async def start_gcs(settings: Settings) -> AsyncIterator[Gcs]:
    """Run the app's lifespan around a Gcs with an admin, an operator and a viewer logged in."""
    app = create_app(settings)
    async with app.router.lifespan_context(app):
        gcs = Gcs(app, settings)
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
