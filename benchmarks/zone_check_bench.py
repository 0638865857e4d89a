"""Route check against the airspace: a 200-point route against 1 000 zones, with and without the index.

The check a delivery gets at planning and at start (``gcs_server/airspace/check.py``):
project the zones into the route's frame, grow them by the buffer, index them in
an STRtree, and test every leg out and back. The peer, measured in the same run,
is the same check with the index replaced by testing every leg against every
zone (what the check would cost without one); both must find the same clashes.

Zones: a random mix of polygons (4-12 corners) and circles over a 6 km square,
with random floors, ceilings and active windows, about a fifth of them obstacles.
Route: a random walk across the square at 60-140 m AMSL.

Target: the indexed check under 50 ms at the median. Prints a table; the last line is JSON.

    python benchmarks/zone_check_bench.py [--zones 1000] [--points 200] [--runs 30]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from collections.abc import Sequence
from datetime import UTC, datetime, timedelta
from typing import Any

import numpy as np
import shapely

from drone_agent.vision.lab.progress import Progress, cpu_name
from gcs_server.airspace.check import Airspace, Buffers, LegWindow, schedule
from gcs_server.models import Zone, ZoneKind
from skydrop_contracts.geo import GeoPoint, LocalProjection

TARGET_MS = 50.0
ORIGIN = GeoPoint(lat=36.38310, lon=127.36630, alt_amsl=72.0)
HALF_SIDE_M = 3000.0
BUFFERS = Buffers(horizontal_m=10.0, vertical_m=5.0)
DEPARTURE = datetime(2030, 6, 1, 12, tzinfo=UTC)


def make_zones(count: int, rng: np.random.Generator) -> list[Zone]:
    projection = LocalProjection.at(ORIGIN)
    zones = []
    for i in range(count):
        north, east = rng.uniform(-HALF_SIDE_M, HALF_SIDE_M, 2)
        size = float(rng.uniform(15.0, 80.0))
        if rng.random() < 0.5:
            lat, lon = projection.reproject(north, east)
            geometry: dict[str, Any] = {
                "type": "circle",
                "center": {"lat": lat, "lon": lon},
                "radius_m": size,
            }
        else:
            corners = int(rng.integers(4, 13))
            angles = np.sort(rng.uniform(0, 2 * math.pi, corners))
            radii = rng.uniform(0.5 * size, size, corners)
            vertices = []
            for angle, radius in zip(angles, radii, strict=True):
                lat, lon = projection.reproject(
                    north + radius * math.cos(angle), east + radius * math.sin(angle)
                )
                vertices.append({"lat": lat, "lon": lon})
            geometry = {"type": "polygon", "vertices": vertices}
        obstacle = rng.random() < 0.2
        floor = 72.0 if obstacle else float(rng.uniform(0.0, 120.0))
        start = DEPARTURE + timedelta(minutes=float(rng.uniform(-120, 60)))
        zones.append(
            Zone(
                id=i + 1,
                name=f"zone {i + 1}",
                kind=ZoneKind.OBSTACLE if obstacle else ZoneKind.KEEP_OUT,
                geometry=geometry,
                floor_amsl_m=floor,
                ceiling_amsl_m=floor + float(rng.uniform(10.0, 150.0)),
                active_from=start,
                active_until=start + timedelta(hours=float(rng.uniform(0.5, 6))),
            )
        )
    return zones


def make_route(count: int, rng: np.random.Generator) -> list[GeoPoint]:
    projection = LocalProjection.at(ORIGIN)
    north, east, points = -HALF_SIDE_M * 0.9, -HALF_SIDE_M * 0.9, []
    step = 2 * 0.9 * HALF_SIDE_M / count
    for _ in range(count):
        lat, lon = projection.reproject(north, east)
        points.append(GeoPoint(lat=lat, lon=lon, alt_amsl=float(rng.uniform(60.0, 140.0))))
        north += step
        east += step * float(rng.uniform(-1.0, 1.0))
    return points


class AllPairs(Airspace):
    """The same check with every leg tested against every zone instead of the STRtree's query."""

    def candidates(self, lines: Sequence[Any]) -> tuple[list[int], list[int]]:
        near = shapely.dwithin(
            np.array(lines, dtype=object)[:, None],
            np.array(self.outlines, dtype=object)[None, :],
            self.buffers.horizontal_m,
        )
        legs, zones = np.nonzero(near)
        return legs.tolist(), zones.tolist()


def check(
    zones: list[Zone], points: list[GeoPoint], windows: list[LegWindow], indexed: bool
) -> int:
    airspace = (Airspace if indexed else AllPairs)(zones, points[0], BUFFERS)
    return len(airspace.violations(points, windows))


def timed(runs: int, label: str, run: Any) -> tuple[list[float], int]:
    times, found = [], 0
    with Progress(runs, label) as bar:
        for _ in range(runs):
            started = time.perf_counter()
            found = run()
            times.append((time.perf_counter() - started) * 1000.0)
            bar.update(ms=times[-1])
    return times, found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--zones", type=int, default=1000)
    parser.add_argument("--points", type=int, default=200)
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    zones, points = make_zones(args.zones, rng), make_route(args.points, rng)
    windows = schedule(DEPARTURE, [(30.0, 30.0)] * (len(points) - 1), 60.0)
    print(
        f"zone_check_bench: {len(points)}-point route, {len(zones)} zones on {cpu_name()}",
        file=sys.stderr,
    )
    indexed, found = timed(args.runs, "STRtree", lambda: check(zones, points, windows, True))
    peer_runs = max(1, args.runs // 5)
    brute, peer_found = timed(peer_runs, "all pairs", lambda: check(zones, points, windows, False))
    assert found == peer_found, f"the index found {found} clashes, all pairs {peer_found}"
    median, peer_median = statistics.median(indexed), statistics.median(brute)
    print()
    print(f"{'check':<24} {'median ms':>10} {'min ms':>9} {'max ms':>9} {'runs':>5}")
    print(
        f"{'STRtree (the GCS)':<24} {median:>10.2f} {min(indexed):>9.2f} {max(indexed):>9.2f} {len(indexed):>5}"
    )
    print(
        f"{'all pairs (no index)':<24} {peer_median:>10.2f} {min(brute):>9.2f} {max(brute):>9.2f} {len(brute):>5}"
    )
    print(
        f"clashes found: {found}; index speed-up {peer_median / median:.1f}x; target < {TARGET_MS:.0f} ms: "
        f"{'ok' if median < TARGET_MS else 'SLOW'}"
    )
    summary = {
        "benchmark": "zone_check_bench",
        "cpu": cpu_name(),
        "points": len(points),
        "zones": len(zones),
        "clashes": found,
        "median_ms": round(median, 2),
        "min_ms": round(min(indexed), 2),
        "max_ms": round(max(indexed), 2),
        "all_pairs_median_ms": round(peer_median, 2),
        "speedup_vs_all_pairs": round(peer_median / median, 1),
        "target_median_ms": TARGET_MS,
        "ok": median < TARGET_MS,
    }
    print(json.dumps(summary))
    return 0 if summary["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
