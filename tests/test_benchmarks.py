"""Every benchmark the README quotes runs, in miniature, and ends with its line of JSON.

The figures themselves are the benchmarks' to measure on a quiet machine; here each one
must run to its end, print a table, and close with JSON that holds its figures (percentiles
in order, targets stated), so that none of them rots unseen.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from typing import Any
from urllib.parse import urlsplit

import pytest

from tests.support.processes import REPO_ROOT
from tests.support.services import (
    chromium_path,
    postgres_url,
    service_missing,
    tcp_reachable,
)

pytestmark = pytest.mark.slow


def _run(*argv: str, timeout_s: float = 180.0) -> dict[str, Any]:
    done = subprocess.run(
        [sys.executable, *argv],
        cwd=REPO_ROOT,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        capture_output=True,
        text=True,
        timeout=timeout_s,
    )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    lines = done.stdout.strip().splitlines()
    assert len(lines) >= 2, "no table before the JSON"
    result = json.loads(lines[-1])
    assert isinstance(result, dict)
    return result


def _finite(*values: Any) -> bool:
    return all(isinstance(v, int | float) and math.isfinite(v) for v in values)


def test_vision_bench() -> None:
    r = _run("benchmarks/vision_bench.py", "--frames", "6")
    assert _finite(r["ssd_fps"], r["classical_fps"]) and r["ssd_fps"] > 0 < r["classical_fps"]
    bands = r["ssd_fps_by_height"]
    assert bands and set(bands) <= {"1-3 m", "3-6 m", "6-10 m", "10-15 m"}
    # The overall rate is the bands' weighted harmonic mean: within their range.
    assert min(bands.values()) * 0.999 <= r["ssd_fps"] <= max(bands.values()) * 1.001
    # ArUco ran on the same frames, in turn with the SSD: the ratio is the two rates'.
    assert r["aruco_fps"] > 0
    assert r["ssd_over_aruco"] == pytest.approx(r["ssd_fps"] / r["aruco_fps"], rel=0.01)
    assert set(r["ssd_over_aruco_by_height"]) == set(bands)


def test_sim_bench() -> None:
    r = _run("benchmarks/sim_bench.py", "--frames", "8", "--fleet", "1", "2", "--seconds", "1")
    assert r["render_median_ms"] <= r["render_p95_ms"]
    assert [f["vehicles"] for f in r["fleet"]] == [1, 2]
    assert _finite(r["vehicles_realtime_one_core"], r["vehicles_target"])


def test_fanout_bench() -> None:
    r = _run(
        "benchmarks/fanout_bench.py",
        *("--agents", "3", "--subscribers", "2", "--seconds", "1", "--warmup", "0.5"),
        *("--hubs", "inprocess"),
    )
    hub = r["results"]["inprocess"]
    # Every sample reached every subscriber, or a newer one of its vehicle did; none stale.
    assert hub["delivered"] + hub["superseded"] == hub["expected"] > 0
    assert hub["lost"] == hub["stale"] == hub["subscribers_cut_off"] == 0
    assert hub["p50_ms"] <= hub["p99_ms"] <= hub["max_ms"]


def test_command_latency() -> None:
    r = _run("-m", "benchmarks.command_latency", "--rounds", "2")
    assert r["rounds"] == 2
    assert r["min_ms"] <= r["p50_ms"] <= r["p95_ms"] <= r["max_ms"] and r["target_p95_ms"] > 0


def test_history_bench() -> None:
    url = urlsplit(postgres_url())
    if not tcp_reachable(url.hostname or "127.0.0.1", url.port or 5432):
        service_missing(f"PostgreSQL at {postgres_url()}")
    r = _run("-m", "benchmarks.history_bench", "--deliveries", "20", "--runs", "3")
    assert r["deliveries"] == 20
    for name in ("delivery_list_filtered_page", "delivery_detail_full_track", "track_csv"):
        assert r[f"{name}_min_ms"] <= r[f"{name}_median_ms"] <= r[f"{name}_p95_ms"]


def test_ui_bench() -> None:
    if chromium_path() is None:
        service_missing("Chromium (set SKYDROP_CHROMIUM)")
    r = _run(
        "-m", "benchmarks.ui_bench", "--vehicles", "3", "--rate", "2", "--duration", "2",
        "--warmup", "1",
    )  # fmt: skip
    assert r["telemetry_sent"] > 0 and r["telemetry_shown"] + r["telemetry_dropped"] >= 1
    assert r["latency_p50_ms"] <= r["latency_p95_ms"] <= r["latency_max_ms"]


def test_zone_check_bench() -> None:
    r = _run("benchmarks/zone_check_bench.py", "--zones", "60", "--points", "20", "--runs", "5")
    assert (r["zones"], r["points"]) == (60, 20) and r["target_median_ms"] == 50.0
    assert _finite(r["median_ms"], r["all_pairs_median_ms"], r["speedup_vs_all_pairs"])
    assert r["min_ms"] <= r["median_ms"] <= r["max_ms"] and r["cpu"]


def test_dispatch_bench() -> None:
    r = _run("benchmarks/dispatch_bench.py", "--parcels", "60", "--vehicles", "8", "--runs", "2")
    assert (r["parcels"], r["vehicles"]) == (60, 8) and r["target_median_s"] == 1.0
    assert r["placed"] + r["unplaced"] == 60 and 0 < r["placed"] <= 8
    assert _finite(r["median_s"], r["peer_median_s"]) and r["min_s"] <= r["median_s"] <= r["max_s"]
    assert r["cpu"]
