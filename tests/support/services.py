"""Optional services for tests: skip on a developer machine, fail in CI.

``.ci/run`` sets ``SKYDROP_CI=1``; there a test whose service (PostgreSQL,
Redis, Chromium) is missing fails instead of skipping, so a broken CI machine
can never look green.
"""

from __future__ import annotations

import os
import shutil
import socket
from contextlib import closing
from typing import NoReturn

import pytest

IN_CI = os.environ.get("SKYDROP_CI") == "1"


def service_missing(reason: str) -> NoReturn:
    if IN_CI:
        pytest.fail(f"required in CI: {reason}", pytrace=False)
    pytest.skip(reason)


def postgres_url() -> str:
    """Admin URL of the test PostgreSQL server; tests create and drop their own databases."""
    return os.environ.get(
        "SKYDROP_TEST_POSTGRES_URL", "postgresql://postgres@127.0.0.1:5432/postgres"
    )


def redis_url() -> str:
    return os.environ.get("SKYDROP_TEST_REDIS_URL", "redis://127.0.0.1:6379/0")


def tcp_reachable(host: str, port: int, timeout_s: float = 1.0) -> bool:
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return True
    except OSError:
        return False


def chromium_path() -> str | None:
    path = os.environ.get("SKYDROP_CHROMIUM", "/usr/bin/chromium")
    return path if shutil.which(path) else None


def free_port(kind: int = socket.SOCK_STREAM) -> int:
    """A port that is free now on 127.0.0.1 (TCP by default, UDP with SOCK_DGRAM)."""
    with closing(socket.socket(socket.AF_INET, kind)) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])
