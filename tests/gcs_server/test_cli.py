"""``skydrop-gcs``: migrate, create users and vehicles (in-process), serve (a real process)."""

from __future__ import annotations

import io
import os
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from gcs_server import migrate
from gcs_server.cli import main
from tests.support.services import free_port

SCRIPT = Path(sys.executable).with_name("skydrop-gcs")
FAST_HASHING = {"SKYDROP_ARGON2_MEMORY_KIB": "1024", "SKYDROP_ARGON2_TIME_COST": "1"}


@pytest.fixture
def cli_env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    env = {"SKYDROP_DATABASE_URL": f"sqlite:///{tmp_path / 'cli.sqlite3'}", **FAST_HASHING}
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    monkeypatch.chdir(tmp_path)  # no stray .env
    return env


def run(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, *argv: str, stdin: str = ""
) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "stdin", io.StringIO(stdin))
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_migrate_then_create_a_user_and_a_vehicle(
    cli_env: dict[str, str], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    assert run(capsys, monkeypatch, "db", "current")[1].strip() == "empty (no Skydrop schema)"
    code, _, err = run(
        capsys, monkeypatch, "create-user", "alice", "--role", "operator", stdin="long enough pw\n"
    )
    assert code == 1 and "skydrop-gcs db upgrade" in err
    assert run(capsys, monkeypatch, "db", "upgrade")[0] == 0
    assert run(capsys, monkeypatch, "db", "current")[1].strip() == migrate.head_revision()
    code, out, _ = run(
        capsys, monkeypatch, "create-user", "alice", "--role", "operator", stdin="long enough pw\n"
    )
    assert code == 0 and "created operator 'alice'" in out
    code, _, err = run(capsys, monkeypatch, "create-user", "alice", stdin="long enough pw\n")
    assert code == 1 and "the username 'alice' is taken" in err
    code, _, err = run(capsys, monkeypatch, "create-user", "bob", stdin="short\n")
    assert code == 2 and "invalid input" in err
    code, out, err = run(
        capsys,
        monkeypatch,
        "add-vehicle",
        "hexa-1",
        "--home-lat",
        "36.3831",
        "--home-lon",
        "127.3663",
        "--home-alt",
        "72",
    )
    assert code == 0 and "shown once" in err
    token = out.strip()
    assert (
        token.startswith("1.") and len(out.splitlines()) == 1
    )  # stdout is just the token, for scripts
    code, _, _ = run(
        capsys,
        monkeypatch,
        "add-vehicle",
        "hexa-2",
        "--home-lat",
        "95",
        "--home-lon",
        "0",
        "--home-alt",
        "0",
    )
    assert code == 2
    assert (
        run(
            capsys,
            monkeypatch,
            "--database-url",
            cli_env["SKYDROP_DATABASE_URL"],
            "db",
            "downgrade",
            "base",
        )[0]
        == 0
    )
    assert run(capsys, monkeypatch, "db", "current")[1].strip() == "empty (no Skydrop schema)"


def test_serve_refuses_an_unmigrated_database_then_serves(cli_env: dict[str, str]) -> None:
    env = {**os.environ, **cli_env}
    port = str(free_port())
    refused = subprocess.run(
        [str(SCRIPT), "serve", "--port", port], env=env, capture_output=True, text=True, timeout=60
    )
    assert refused.returncode == 1 and "Run `skydrop-gcs db upgrade`" in refused.stderr
    migrate.upgrade(cli_env["SKYDROP_DATABASE_URL"])
    server = subprocess.Popen([str(SCRIPT), "serve", "--host", "127.0.0.1", "--port", port], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                health = httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=1)
                break
            except httpx.TransportError:
                assert server.poll() is None, server.stderr.read() if server.stderr else ""
                assert time.monotonic() < deadline, "the server did not come up"
                time.sleep(0.1)
        assert health.json()["status"] == "ok"
    finally:
        server.terminate()
        server.wait(timeout=15)
