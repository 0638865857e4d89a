"""The composition root of the HTTP app: ``create_app(settings)``."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI

from . import __version__
from .api.errors import install_error_handlers
from .api.middleware import AccessLog, BodyLimit, SecurityHeaders
from .api.routes import api_router
from .api.ws import router as ws_router
from .config import Settings
from .runtime import open_runtime
from .web import mount_web

DESCRIPTION = """\
Skydrop's ground control station: parcels, delivery routes, vehicles, operators
and flight history. Log in with `POST /api/auth/login`, then send
`Authorization: Bearer <access_token>` (the browser uses the session cookie).
Every error answer is `{"detail": "<message>"}`.
"""


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        async with open_runtime(settings) as runtime:
            app.state.runtime = runtime
            yield

    app = FastAPI(
        title="Skydrop GCS", version=__version__, description=DESCRIPTION, lifespan=lifespan
    )
    install_error_handlers(app)
    app.include_router(api_router)
    app.include_router(ws_router)
    mount_web(app, settings.web_dir)  # last: its catch-all must not shadow the API
    app.add_middleware(BodyLimit, max_bytes=settings.max_body_bytes)
    app.add_middleware(SecurityHeaders)
    app.add_middleware(AccessLog)
    return app
