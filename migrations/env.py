"""Alembic environment: migrates the database named by the Skydrop settings.

``gcs_server.migrate`` passes the URL explicitly; the plain ``alembic`` command
falls back to ``Settings().database_url``. Migrations run on a blocking driver
(sqlite3 / psycopg), so they work from inside or outside an event loop.
"""

from __future__ import annotations

from logging.config import fileConfig

from alembic import context

from gcs_server.db import create_sync_engine_for
from gcs_server.models import Base

config = context.config
target_metadata = Base.metadata
if config.config_file_name is not None:  # the plain `alembic` command: log as alembic.ini says
    fileConfig(config.config_file_name, disable_existing_loggers=False)


def _database_url() -> str:
    url = config.get_main_option("sqlalchemy.url")
    if url:
        return url
    from gcs_server.config import Settings

    return Settings().database_url


def run_migrations_offline() -> None:
    context.configure(
        url=_database_url(),
        target_metadata=target_metadata,
        literal_binds=True,
        render_as_batch=True,
    )
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_online() -> None:
    engine = create_sync_engine_for(_database_url())
    try:
        with engine.connect() as connection:
            context.configure(
                connection=connection,
                target_metadata=target_metadata,
                # SQLite cannot ALTER most things; batch mode rebuilds the table instead.
                render_as_batch=connection.dialect.name == "sqlite",
                compare_type=True,
            )
            with context.begin_transaction():
                context.run_migrations()
    finally:
        engine.dispose()


if context.is_offline_mode():
    run_migrations_offline()
else:
    run_migrations_online()
