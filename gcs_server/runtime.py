"""The Runtime: everything the running GCS holds, built once in the app's lifespan.

Routes reach it through ``gcs_server.api.deps``; nothing lives at module level.
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import dataclass

from sqlalchemy.ext.asyncio import AsyncEngine, AsyncSession, async_sessionmaker

from .config import Settings
from .db import create_engine_for, session_factory
from .link.service import AgentLink, open_link
from .migrate import check_schema
from .security import PasswordHasher
from .services.dispatch import CommandDispatcher
from .throttle import LoginThrottle
from .tiles import MBTiles


@dataclass(slots=True)
class Runtime:
    settings: Settings
    engine: AsyncEngine
    sessions: async_sessionmaker[AsyncSession]
    passwords: PasswordHasher
    login_throttle: LoginThrottle
    dispatcher: CommandDispatcher
    #: The agent link (sessions, hub, live fan-out); None only in a runtime built without it.
    link: AgentLink | None = None
    #: The base map's tiles when ``map_mbtiles_path`` names a file.
    tiles: MBTiles | None = None


@asynccontextmanager
async def open_runtime(settings: Settings) -> AsyncIterator[Runtime]:
    """Connect, refuse an out-of-date schema, build the parts; dispose of them on exit."""
    tiles = None if settings.map_mbtiles_path is None else MBTiles(settings.map_mbtiles_path)
    engine = create_engine_for(settings.database_url)
    try:
        await check_schema(engine)
        sessions = session_factory(engine)
        async with open_link(settings, sessions) as link:
            yield Runtime(
                settings=settings,
                engine=engine,
                sessions=sessions,
                passwords=PasswordHasher(settings),
                login_throttle=LoginThrottle(settings.login_max_failures, settings.login_window_s),
                dispatcher=link.dispatcher,
                link=link,
                tiles=tiles,
            )
    finally:
        await engine.dispose()
        if tiles is not None:
            tiles.close()
