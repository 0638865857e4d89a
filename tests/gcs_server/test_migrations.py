"""The schema comes only from migrations: head equals the models, downgrade works, old schemas are refused."""

from __future__ import annotations

from pathlib import Path

import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import inspect

from gcs_server import migrate
from gcs_server.db import create_sync_engine_for
from gcs_server.main import create_app
from gcs_server.models import Base
from tests.conftest import settings_for


def _differences(url: str) -> list[object]:
    engine = create_sync_engine_for(url)
    try:
        with engine.connect() as connection:
            context = MigrationContext.configure(
                connection, opts={"compare_type": True, "compare_server_default": True}
            )
            return list(compare_metadata(context, Base.metadata))
    finally:
        engine.dispose()


def _tables(url: str) -> set[str]:
    engine = create_sync_engine_for(url)
    try:
        return set(inspect(engine).get_table_names())
    finally:
        engine.dispose()


def test_upgrade_head_is_exactly_the_models_and_downgrade_reverses_it(
    empty_database_url: str,
) -> None:
    migrate.upgrade(empty_database_url)
    assert _differences(empty_database_url) == []
    assert migrate.current_revision(empty_database_url) == migrate.head_revision()
    migrate.downgrade(empty_database_url, "base")
    assert _tables(empty_database_url) <= {"alembic_version"}
    assert migrate.current_revision(empty_database_url) is None
    migrate.upgrade(empty_database_url)
    assert _differences(empty_database_url) == []


def test_each_step_down_and_up_again(empty_database_url: str) -> None:
    script = ScriptDirectory(str(migrate.MIGRATIONS_DIR))
    revisions = [r.revision for r in reversed(list(script.walk_revisions()))]
    for revision in revisions:
        migrate.upgrade(empty_database_url, revision)
    for older in [*reversed(revisions[:-1]), "base"]:
        migrate.downgrade(empty_database_url, older)
        migrate.upgrade(empty_database_url, "head")
        migrate.downgrade(empty_database_url, older)
    assert migrate.current_revision(empty_database_url) is None


def test_one_head() -> None:
    assert len(ScriptDirectory(str(migrate.MIGRATIONS_DIR)).get_heads()) == 1


async def test_the_server_refuses_an_old_schema_and_names_the_command(
    empty_database_url: str, tmp_path: Path
) -> None:
    app = create_app(settings_for(empty_database_url, tmp_path))
    with pytest.raises(
        migrate.SchemaOutOfDate, match=r"has no Skydrop schema.*Run `skydrop-gcs db upgrade`"
    ):
        async with app.router.lifespan_context(app):
            pass
    first = [r.revision for r in ScriptDirectory(str(migrate.MIGRATIONS_DIR)).walk_revisions()][-1]
    migrate.upgrade(empty_database_url, first)
    if first != migrate.head_revision():
        with pytest.raises(migrate.SchemaOutOfDate, match=f"is at schema revision {first}"):
            async with app.router.lifespan_context(app):
                pass
