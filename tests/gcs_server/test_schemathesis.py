"""Schemathesis against the live OpenAPI schema: generated requests never get a 5xx.

A real ``skydrop-gcs serve`` process on PostgreSQL, an admin's bearer token on
every request (so the generator gets past authentication), a bounded number of
examples per operation.
"""

from __future__ import annotations

import asyncio
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.checks import not_a_server_error
from sqlalchemy.engine import make_url

from gcs_server import migrate
from gcs_server.config import Settings
from gcs_server.main import create_app
from skydrop_contracts.enums import Role
from tests.conftest import new_database, settings_for
from tests.support.gcs import start_gcs
from tests.support.gcs_client import PASSWORD
from tests.support.services import IN_CI, free_port, postgres_url, tcp_reachable

#: Ending our own session would only make the rest of the run unauthenticated.
SKIPPED_PATHS = ("/api/auth/logout",)


@dataclass(frozen=True)
class LiveGcs:
    url: str
    token: str


def _admin_token(database_url: str, directory: Path) -> str:
    async def login() -> str:
        async with start_gcs(settings_for(database_url, directory)) as gcs:
            await gcs.add_user(Role.ADMIN, "fuzz-admin")
            answer = await gcs.anon.post(
                "/api/auth/login", json={"username": "fuzz-admin", "password": PASSWORD}
            )
            return str(answer.json()["access_token"])

    return asyncio.run(login())


def _backend() -> str:
    """PostgreSQL, the stricter backend (integer ranges, NUL bytes); SQLite on a dev machine without it."""
    url = make_url(postgres_url())
    if IN_CI or tcp_reachable(url.host or "127.0.0.1", url.port or 5432):
        return "postgres"
    return "sqlite"


@pytest.fixture(scope="module")
def live_gcs(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveGcs]:
    directory = tmp_path_factory.mktemp("fuzz")
    with new_database(_backend(), directory) as database_url:
        migrate.upgrade(database_url)
        token = _admin_token(database_url, directory)
        port = free_port()
        env = {**os.environ, "SKYDROP_DATABASE_URL": database_url, "SKYDROP_WEB_DIR": str(directory / "no-ui"),
               "SKYDROP_LOG_LEVEL": "warning", "SKYDROP_ARGON2_MEMORY_KIB": "1024", "SKYDROP_ARGON2_TIME_COST": "1"}  # fmt: skip
        command = [str(Path(sys.executable).with_name("skydrop-gcs")), "serve", "--port", str(port)]
        server = subprocess.Popen(
            command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
        )
        url = f"http://127.0.0.1:{port}"
        try:
            deadline = time.monotonic() + 30
            while True:
                try:
                    httpx.get(f"{url}/api/health", timeout=1)
                    break
                except httpx.TransportError:
                    assert server.poll() is None and time.monotonic() < deadline, (
                        "skydrop-gcs serve did not start"
                    )
                    time.sleep(0.1)
            yield LiveGcs(url=url, token=token)
        finally:
            server.terminate()
            _, errors = server.communicate(timeout=15)
        # A 5xx is logged with its traceback; show it with the failing case.
        assert "request.failed" not in errors, errors[-4000:]


# The schema the server publishes, built from the same code (building the app opens nothing).
_APP = create_app(Settings(_env_file=None, database_url="sqlite://"))
schema = schemathesis.openapi.from_dict(_APP.openapi()).exclude(path=list(SKIPPED_PATHS))
# The fuzzing phase only: the coverage phase's exhaustive boundary combinations are
# about 1 700 requests here, far over this test's budget (boundaries of ids and pages
# are pinned by the API tests).
schema.config.phases.coverage.enabled = False


@schema.parametrize()
@settings(max_examples=12, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
def test_no_server_errors(case: schemathesis.Case, live_gcs: LiveGcs) -> None:
    case.call_and_validate(
        base_url=live_gcs.url,
        headers={"Authorization": f"Bearer {live_gcs.token}"},
        checks=[not_a_server_error],
        timeout=30,
    )
