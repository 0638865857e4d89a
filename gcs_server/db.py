"""Database engines and sessions for SQLite (aiosqlite) and PostgreSQL (psycopg 3)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import URL, make_url
from sqlalchemy.ext.asyncio import (
    AsyncEngine,
    AsyncSession,
    async_sessionmaker,
    create_async_engine,
)


class DatabaseUrlError(ValueError):
    """The configured database URL names a backend Skydrop does not support."""


def async_url(raw: str) -> URL:
    """The URL with the async driver Skydrop uses: ``sqlite+aiosqlite`` or ``postgresql+psycopg``.

    Plain ``sqlite://``, ``postgresql://`` and ``postgres://`` URLs (and other
    drivers of the same backends) are accepted and normalised.
    """
    if raw.startswith("postgres://"):
        raw = "postgresql://" + raw.removeprefix("postgres://")
    url = make_url(raw)
    backend = url.get_backend_name()
    if backend == "sqlite":
        return url.set(drivername="sqlite+aiosqlite")
    if backend == "postgresql":
        return url.set(drivername="postgresql+psycopg")
    raise DatabaseUrlError(
        f"unsupported database {backend!r}: use sqlite:///path or postgresql://…"
    )


def sync_url(raw: str) -> URL:
    """The same database with a blocking driver (``sqlite`` / ``postgresql+psycopg``), for migrations."""
    url = async_url(raw)
    return url.set(drivername="sqlite") if url.get_backend_name() == "sqlite" else url


def sqlite_file(url: URL) -> Path | None:
    """The file of a SQLite URL, or None for other backends and in-memory databases."""
    if url.get_backend_name() != "sqlite" or url.database in (None, "", ":memory:"):
        return None
    return Path(url.database)


def _sqlite_pragmas(dbapi_connection: Any, _record: Any) -> None:
    # SQLite checks foreign keys only when asked, per connection; WAL lets readers
    # run during a write, and the busy timeout makes a writer wait instead of failing.
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA busy_timeout=10000")
    cursor.close()


def _prepare(url: URL) -> dict[str, Any]:
    path = sqlite_file(url)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
    return {"pool_pre_ping": url.get_backend_name() == "postgresql"}


def create_engine_for(raw_url: str) -> AsyncEngine:
    url = async_url(raw_url)
    engine = create_async_engine(url, **_prepare(url))
    if url.get_backend_name() == "sqlite":
        event.listen(engine.sync_engine, "connect", _sqlite_pragmas)
    return engine


def create_sync_engine_for(raw_url: str) -> Engine:
    url = sync_url(raw_url)
    engine = create_engine(url, **_prepare(url))
    if url.get_backend_name() == "sqlite":
        event.listen(engine, "connect", _sqlite_pragmas)
    return engine


def session_factory(engine: AsyncEngine) -> async_sessionmaker[AsyncSession]:
    # Objects stay readable after commit: services return them to routes and dispatchers.
    return async_sessionmaker(engine, expire_on_commit=False)
