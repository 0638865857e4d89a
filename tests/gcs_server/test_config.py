"""Settings from the environment and .env, database URL handling."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from pydantic import ValidationError

from gcs_server.config import Settings
from gcs_server.db import DatabaseUrlError, async_url, sync_url


def test_defaults_put_sqlite_in_the_data_folder(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.chdir(tmp_path)
    settings = Settings()
    assert settings.port == 8000 and settings.host == "127.0.0.1"
    assert settings.database_url == "sqlite:///data/skydrop.sqlite3"
    assert settings.vehicle_flight_time_s == 21 * 60 and settings.vehicle_max_payload_kg == 5.0
    assert settings.map_tile_url == "" and settings.redis_url == ""


def test_environment_and_dotenv(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / ".env").write_text("SKYDROP_PORT=9001\nSKYDROP_DATA_DIR=/srv/skydrop\n")
    monkeypatch.setenv("SKYDROP_PORT", "9002")  # the environment wins over .env
    settings = Settings()
    assert settings.port == 9002
    assert settings.database_url == "sqlite:////srv/skydrop/skydrop.sqlite3"


@pytest.mark.parametrize(
    "override",
    [
        {"port": 0},
        {"alt_amsl_min_m": 100.0, "alt_amsl_max_m": 50.0},
        {"telemetry_stale_s": 20.0},
        {"log_level": "loud"},
    ],
)
def test_inconsistent_settings_are_refused(override: dict[str, Any]) -> None:
    with pytest.raises(ValidationError):
        Settings(_env_file=None, **override)


@pytest.mark.parametrize(
    ("given", "async_form", "sync_form"),
    [
        (
            "sqlite:///data/x.sqlite3",
            "sqlite+aiosqlite:///data/x.sqlite3",
            "sqlite:///data/x.sqlite3",
        ),
        (
            "postgresql://u:p@h:5433/db",
            "postgresql+psycopg://u:***@h:5433/db",
            "postgresql+psycopg://u:***@h:5433/db",
        ),
        ("postgres://u@h/db", "postgresql+psycopg://u@h/db", "postgresql+psycopg://u@h/db"),
        (
            "postgresql+asyncpg://u@h/db",
            "postgresql+psycopg://u@h/db",
            "postgresql+psycopg://u@h/db",
        ),
    ],
)
def test_database_urls_are_normalised(given: str, async_form: str, sync_form: str) -> None:
    assert str(async_url(given)) == async_form
    assert str(sync_url(given)) == sync_form


def test_other_databases_are_refused_by_name() -> None:
    with pytest.raises(DatabaseUrlError, match="unsupported database 'mysql'"):
        async_url("mysql://u@h/db")
