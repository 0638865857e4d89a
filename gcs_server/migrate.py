"""Schema migrations (Alembic in ``migrations/``) and the schema check at start-up."""

from __future__ import annotations

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Connection
from sqlalchemy.ext.asyncio import AsyncEngine

from .config import SOURCE_ROOT
from .db import create_sync_engine_for

MIGRATIONS_DIR = SOURCE_ROOT / "migrations"
UPGRADE_COMMAND = "skydrop-gcs db upgrade"


class SchemaOutOfDate(RuntimeError):
    """The database is not at the schema this code needs."""


def alembic_config(database_url: str) -> Config:
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS_DIR))
    # ConfigParser interpolation: a literal % in a password must be doubled.
    config.set_main_option("sqlalchemy.url", database_url.replace("%", "%%"))
    return config


def upgrade(database_url: str, revision: str = "head") -> None:
    command.upgrade(alembic_config(database_url), revision)


def downgrade(database_url: str, revision: str) -> None:
    command.downgrade(alembic_config(database_url), revision)


def head_revision() -> str:
    head = ScriptDirectory(str(MIGRATIONS_DIR)).get_current_head()
    if head is None:
        raise RuntimeError(f"no migrations in {MIGRATIONS_DIR}")
    return head


def _revision_of(connection: Connection) -> str | None:
    return MigrationContext.configure(connection).get_current_revision()


def current_revision(database_url: str) -> str | None:
    engine = create_sync_engine_for(database_url)
    try:
        with engine.connect() as connection:
            return _revision_of(connection)
    finally:
        engine.dispose()


def _require_head(current: str | None) -> None:
    head = head_revision()
    if current != head:
        state = "has no Skydrop schema" if current is None else f"is at schema revision {current}"
        raise SchemaOutOfDate(
            f"the database {state}; this GCS needs revision {head}. Run `{UPGRADE_COMMAND}` "
            "(with the same SKYDROP_DATABASE_URL) and start again."
        )


def check_schema_sync(database_url: str) -> None:
    """Raise ``SchemaOutOfDate``, naming the upgrade command, unless the database is at head."""
    _require_head(current_revision(database_url))


async def check_schema(engine: AsyncEngine) -> None:
    async with engine.connect() as connection:
        _require_head(await connection.run_sync(_revision_of))
