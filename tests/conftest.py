"""Root fixtures: databases on both backends, GCS settings and a running GCS.

Databases
    ``database_url``        a fresh, migrated database per test, parametrised over
                            ``sqlite`` (a file in tmp_path) and ``postgres`` (a database
                            with a random name, created from a migrated template and
                            dropped afterwards). PostgreSQL comes from
                            ``tests/support/services.postgres_url()``: missing, it skips
                            on a dev machine and fails in CI.
    ``sqlite_database_url`` the same, SQLite only.
    ``empty_database_url``  a fresh database with no schema, both backends (migration tests).
    ``new_database(backend, dir)``  the same as a context manager, for wider-scoped fixtures.

The GCS
    ``gcs_settings``        Settings for ``database_url`` with fast password hashing,
                            a data dir in tmp_path and no web UI.
    ``gcs``                 a started GCS (``tests.support.gcs.Gcs``, a ``GcsClient``):
                            ``gcs.admin``, ``gcs.operator``, ``gcs.viewer`` (logged-in httpx
                            clients), ``gcs.anon``, helpers ``create_vehicle()``,
                            ``create_parcel()``, ``create_delivery()`` and the rest of
                            ``tests/support/gcs_client.py``.
    ``make_gcs``            ``await make_gcs(**setting_overrides)``: another started GCS on
                            the same database with changed settings.
"""

from __future__ import annotations

import shutil
import uuid
from collections.abc import AsyncIterator, Awaitable, Callable, Iterator
from contextlib import AsyncExitStack, contextmanager
from pathlib import Path
from typing import Any

import psycopg
import pytest
from psycopg import sql
from sqlalchemy.engine import make_url

from gcs_server import migrate
from gcs_server.config import Settings
from tests.support.gcs import Gcs, start_gcs
from tests.support.services import postgres_url, service_missing, tcp_reachable

BACKENDS = ("sqlite", "postgres")

# --------------------------------------------------------------------------- PostgreSQL


def _admin_connection() -> psycopg.Connection[Any]:
    url = make_url(postgres_url())
    if not tcp_reachable(url.host or "127.0.0.1", url.port or 5432):
        service_missing(
            f"PostgreSQL is not reachable at {url.host}:{url.port or 5432} (SKYDROP_TEST_POSTGRES_URL)"
        )
    return psycopg.connect(postgres_url(), autocommit=True)


def _database_url_named(name: str) -> str:
    return make_url(postgres_url()).set(database=name).render_as_string(hide_password=False)


def _create_postgres_database(template: str | None = None) -> str:
    name = f"skydrop_test_{uuid.uuid4().hex[:12]}"
    with _admin_connection() as conn:
        statement = sql.SQL("CREATE DATABASE {}").format(sql.Identifier(name))
        if template is not None:
            statement = sql.SQL("CREATE DATABASE {} TEMPLATE {}").format(
                sql.Identifier(name), sql.Identifier(template)
            )
        conn.execute(statement)
    return name


def _drop_postgres_database(name: str) -> None:
    with _admin_connection() as conn:
        conn.execute(
            sql.SQL("DROP DATABASE IF EXISTS {} WITH (FORCE)").format(sql.Identifier(name))
        )


@pytest.fixture(scope="session")
def _postgres_template() -> Iterator[str]:
    """A database migrated once per run; each test copies it (much faster than migrating)."""
    name = _create_postgres_database()
    try:
        migrate.upgrade(_database_url_named(name))
        yield name
    finally:
        _drop_postgres_database(name)


@pytest.fixture(scope="session")
def _sqlite_template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("sqlite-template") / "template.sqlite3"
    migrate.upgrade(f"sqlite:///{path}")
    return path


# --------------------------------------------------------------------------- databases


@contextmanager
def new_database(backend: str, directory: Path) -> Iterator[str]:
    """A new empty database (no schema) on ``backend``; a PostgreSQL one is dropped on exit."""
    if backend == "sqlite":
        yield f"sqlite:///{directory / f'gcs-{uuid.uuid4().hex[:8]}.sqlite3'}"
        return
    name = _create_postgres_database()
    try:
        yield _database_url_named(name)
    finally:
        _drop_postgres_database(name)


def _fresh_database(
    backend: str, request: pytest.FixtureRequest, tmp_path: Path, migrated: bool
) -> Iterator[str]:
    if backend == "sqlite":
        path = tmp_path / "gcs.sqlite3"
        if migrated:
            shutil.copyfile(request.getfixturevalue("_sqlite_template"), path)
        yield f"sqlite:///{path}"
        return
    template = request.getfixturevalue("_postgres_template") if migrated else None
    name = _create_postgres_database(template)
    try:
        yield _database_url_named(name)
    finally:
        _drop_postgres_database(name)


@pytest.fixture(
    params=[
        pytest.param(b, marks=[pytest.mark.postgres] if b == "postgres" else []) for b in BACKENDS
    ]
)
def database_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    yield from _fresh_database(request.param, request, tmp_path, migrated=True)


@pytest.fixture
def sqlite_database_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    yield from _fresh_database("sqlite", request, tmp_path, migrated=True)


@pytest.fixture(
    params=[
        pytest.param(b, marks=[pytest.mark.postgres] if b == "postgres" else []) for b in BACKENDS
    ]
)
def empty_database_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    yield from _fresh_database(request.param, request, tmp_path, migrated=False)


# --------------------------------------------------------------------------- the GCS


def settings_for(database_url: str, tmp_path: Path, **overrides: Any) -> Settings:
    """Settings for tests: the given database, cheap argon2, nothing read from the environment's .env."""
    values: dict[str, Any] = {
        "database_url": database_url,
        "data_dir": tmp_path / "data",
        "web_dir": tmp_path / "no-web-ui",
        "argon2_time_cost": 1,
        "argon2_memory_kib": 1024,
        "log_level": "warning",
        # Tests fly back to back; a turnaround test sets its own.
        "turnaround_s": 0.0,
    }
    values.update(overrides)
    return Settings(_env_file=None, **values)


@pytest.fixture
def gcs_settings(database_url: str, tmp_path: Path) -> Settings:
    return settings_for(database_url, tmp_path)


@pytest.fixture
async def gcs(gcs_settings: Settings) -> AsyncIterator[Gcs]:
    async with start_gcs(gcs_settings) as started:
        yield started


@pytest.fixture
async def make_gcs(
    database_url: str, tmp_path: Path
) -> AsyncIterator[Callable[..., Awaitable[Gcs]]]:
    async with AsyncExitStack() as stack:

        async def make(**overrides: Any) -> Gcs:
            return await stack.enter_async_context(
                start_gcs(settings_for(database_url, tmp_path, **overrides))
            )

        yield make
