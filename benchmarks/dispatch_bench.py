"""Dispatch planning: 1 000 queued parcels over 100 vehicles, the GCS's planner against a scalar peer.

The planner of ``POST /api/dispatch/plan`` (``gcs_server/dispatch/planner.py``)
computes every vehicle's round trip to a parcel's pad at once with numpy. The
peer, measured in the same run, is the same choice made one vehicle at a time
with the scalar route estimate (``flightplan.validation.estimate`` on each
candidate route); both must make the same assignments.

Fleet: vehicles at random home pads over a 10 km square, payloads 2-8 kg, some
batteries part-charged. Parcels: 0.3-7 kg with priorities 0-3, to 200 random
destination pads in the same square (a few out of every battery's reach).

Target: the plan under 1 s at the median. Prints a table; the last line is JSON.

    python benchmarks/dispatch_bench.py [--parcels 1000] [--vehicles 100] [--runs 5]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from datetime import UTC, datetime, timedelta

import numpy as np

from drone_agent.vision.lab.progress import Progress, cpu_name
from gcs_server.dispatch.planner import (
    Assignment,
    Candidate,
    Plan,
    QueuedParcel,
    Unplaced,
    plan,
    queue_order,
    route,
)
from gcs_server.flightplan.validation import FlightEnvelope, estimate
from skydrop_contracts.geo import GeoPoint, LocalProjection, distance_m

TARGET_S = 1.0
ORIGIN = GeoPoint(lat=36.38310, lon=127.36630, alt_amsl=72.0)
HALF_SIDE_M = 5000.0
CRUISE_HEIGHT_M = 30.0
ENVELOPE = FlightEnvelope(
    flight_time_s=1260.0,
    cruise_speed_m_s=10.0,
    climb_speed_m_s=2.5,
    descent_speed_m_s=1.5,
    battery_reserve_pct=20.0,
    landing_allowance_s=60.0,
)


def _spot(rng: np.random.Generator, projection: LocalProjection, scale: float = 1.0) -> GeoPoint:
    north, east = rng.uniform(-HALF_SIDE_M * scale, HALF_SIDE_M * scale, 2)
    lat, lon = projection.reproject(float(north), float(east))
    return GeoPoint(lat=lat, lon=lon, alt_amsl=float(rng.uniform(60.0, 90.0)))


def make_world(
    parcels: int, vehicles: int, rng: np.random.Generator
) -> tuple[list[QueuedParcel], list[Candidate]]:
    projection = LocalProjection.at(ORIGIN)
    fleet = [
        Candidate(
            vehicle_id=i + 1,
            name=f"hexa-{i + 1}",
            home=_spot(rng, projection),
            max_payload_kg=float(rng.choice([2.0, 5.0, 8.0])),
            envelope=ENVELOPE,
            battery_pct=None if rng.random() < 0.7 else float(rng.uniform(40.0, 100.0)),
        )
        for i in range(vehicles)
    ]
    pads = [_spot(rng, projection, 1.6) for _ in range(200)]
    start = datetime(2030, 6, 1, 8, tzinfo=UTC)
    queue = [
        QueuedParcel(
            parcel_id=i + 1,
            tracking_code=f"SD-{i + 1:06d}",
            weight_kg=float(rng.uniform(0.3, 7.0)),
            priority=int(rng.integers(0, 4)),
            created_at=start + timedelta(seconds=float(rng.uniform(0, 36000))),
            pad_name=f"pad {(pad := int(rng.integers(0, len(pads)))) + 1}",
            destination=pads[pad],
        )
        for i in range(parcels)
    ]
    return queue, fleet


def scalar_plan(parcels: Sequence[QueuedParcel], fleet: Sequence[Candidate]) -> Plan:
    """The same choices, one candidate route at a time with the scalar estimate."""
    free = {c.vehicle_id for c in fleet}
    assignments: list[Assignment] = []
    unplaced: list[Unplaced] = []
    for parcel in queue_order(parcels):
        best: tuple[float, float, Candidate, float] | None = None
        for vehicle in fleet:
            if vehicle.vehicle_id not in free or vehicle.max_payload_kg < parcel.weight_kg:
                continue
            trip = estimate(route(vehicle.home, parcel.destination, CRUISE_HEIGHT_M), ENVELOPE)
            if trip.round_trip_time_s > vehicle.usable_s:
                continue
            key = (
                distance_m(vehicle.home, parcel.destination),
                trip.round_trip_time_s - vehicle.usable_s,
            )
            if best is None or key < best[:2]:
                best = (*key, vehicle, trip.round_trip_time_s)
        if best is None:
            unplaced.append(Unplaced(parcel.parcel_id, "no free vehicle"))
            continue
        distance, _, vehicle, trip_s = best
        free.discard(vehicle.vehicle_id)
        points = route(vehicle.home, parcel.destination, CRUISE_HEIGHT_M)
        assignments.append(
            Assignment(
                parcel.parcel_id, vehicle.vehicle_id, points, distance, trip_s, vehicle.usable_s, ""
            )
        )
    return Plan(assignments, unplaced)


def timed(runs: int, label: str, run: Callable[[], Plan]) -> tuple[list[float], Plan]:
    times: list[float] = []
    result = Plan([], [])
    with Progress(runs, label) as bar:
        for _ in range(runs):
            started = time.perf_counter()
            result = run()
            times.append(time.perf_counter() - started)
            bar.update(s=times[-1])
    return times, result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parcels", type=int, default=1000)
    parser.add_argument("--vehicles", type=int, default=100)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--seed", type=int, default=11)
    args = parser.parse_args()
    parcels, fleet = make_world(args.parcels, args.vehicles, np.random.default_rng(args.seed))
    print(
        f"dispatch_bench: {len(parcels)} parcels over {len(fleet)} vehicles on {cpu_name()}",
        file=sys.stderr,
    )
    fast, result = timed(args.runs, "planner", lambda: plan(parcels, fleet, CRUISE_HEIGHT_M))
    slow, peer = timed(max(1, args.runs // 2), "scalar peer", lambda: scalar_plan(parcels, fleet))
    ours = [(a.parcel_id, a.vehicle_id) for a in result.assignments]
    theirs = [(a.parcel_id, a.vehicle_id) for a in peer.assignments]
    assert ours == theirs, "the planner and the scalar peer chose differently"
    median, peer_median = statistics.median(fast), statistics.median(slow)
    print()
    print(f"{'planner':<28} {'median s':>9} {'min s':>8} {'max s':>8} {'runs':>5}")
    for label, times in (("numpy (the GCS)", fast), ("scalar estimate (peer)", slow)):
        print(
            f"{label:<28} {statistics.median(times):>9.3f} {min(times):>8.3f} {max(times):>8.3f} {len(times):>5}"
        )
    print(
        f"placed {len(result.assignments)}, unplaced {len(result.unplaced)}; "
        f"speed-up {peer_median / median:.1f}x; target < {TARGET_S:g} s: "
        f"{'ok' if median < TARGET_S else 'SLOW'}"
    )
    summary = {
        "benchmark": "dispatch_bench",
        "cpu": cpu_name(),
        "parcels": len(parcels),
        "vehicles": len(fleet),
        "placed": len(result.assignments),
        "unplaced": len(result.unplaced),
        "median_s": round(median, 4),
        "min_s": round(min(fast), 4),
        "max_s": round(max(fast), 4),
        "peer_median_s": round(peer_median, 4),
        "speedup_vs_peer": round(peer_median / median, 1) if median > 0 else math.inf,
        "target_median_s": TARGET_S,
        "ok": median < TARGET_S,
    }
    print(json.dumps(summary))
    return 0 if summary["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
