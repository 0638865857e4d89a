"""Part 4 of issue 26: four vehicles' deliveries through the dispatch API, at once, to the end.

Four simulators at four home pads, each with its agent; four queued parcels to four
destination pads, planned (``/api/dispatch/plan``) and applied (``/apply``) onto them by
the dispatch's own choice. A and B fly crossing routes, so the strategic deconfliction
refuses B's start (409, naming A, with the earliest clear start) while A flies, and B
starts once A is home; C and D fly clear of both meanwhile. Every delivery completes, and
the simulators' truth logs, lined up on the wall clock, show that no two vehicles were
ever within both separation minima at once (``SKYDROP_SEPARATION_HORIZONTAL_M`` and
``SKYDROP_SEPARATION_VERTICAL_M``).

The landing is not the subject: no cameras, pads without markers, landings by position.
"""

from __future__ import annotations

import asyncio
import itertools
import json
import math
import time
from collections.abc import AsyncIterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from drone_agent.sim.world import DEFAULT_WORLD_PATH, World
from gcs_server.config import Settings
from skydrop_contracts.geo import GeoPoint, LocalProjection
from tests.support.system import GcsProcess, System, wait_until

from .conftest import (
    FLIGHT_TIMEOUT_S,
    SPEED,
    Drone,
    assert_events_once_and_complete,
    launch,
    states,
    story,
)

ENDED = ("completed", "returned", "aborted", "failed")
#: Four simulators and four agents share two cores. At speed 5 each simulator sends
#: its agent some 2 000 datagrams a second, and the agents, starved, lost a third of them at
#: their full socket buffers: commands' answers with them. Half that speed keeps the link whole.
FLEET_SPEED = min(SPEED, 2.5)
#: Each falls further behind real time than one alone, and a loaded CI machine stretches it more.
FLEET_TIMEOUT_S = 2 * FLIGHT_TIMEOUT_S * SPEED / FLEET_SPEED
#: Over the whole scenario's waits, so that a stall fails with the processes' logs and not
#: with the suite's per-test limit.
TEST_TIMEOUT_S = FLEET_TIMEOUT_S + 120.0


@dataclass(frozen=True)
class Leg:
    """One vehicle's delivery: home pad and destination pad, (north, east) m from the world's
    origin, and its parcel's priority (the queue order dispatch takes them in)."""

    home_ne_m: tuple[float, float]
    pad_ne_m: tuple[float, float]
    priority: int


#: A's and B's routes cross 60 m north of A's home; C's and D's stay over 80 m from every
#: other leg (the deconfliction's volumes are 2 × 25 m apart at the closest). Taken in
#: priority order, each destination pad is nearest its own vehicle among those still free:
#: dispatch makes exactly these pairs.
LAYOUT = {
    "a": Leg((0.0, 0.0), (120.0, 0.0), 4),
    "b": Leg((10.0, 70.0), (100.0, -56.0), 3),
    "c": Leg((-60.0, -120.0), (-140.0, -160.0), 2),
    "d": Leg((-80.0, 80.0), (-160.0, 130.0), 1),
}


def at(projection: LocalProjection, north_east_m: tuple[float, float], alt_amsl: float) -> GeoPoint:
    lat, lon = projection.reproject(*north_east_m)
    return GeoPoint(lat=lat, lon=lon, alt_amsl=alt_amsl)


@dataclass(frozen=True)
class Track:
    """A vehicle's true path from its simulator's truth log, on the wall clock."""

    wall_s: np.ndarray
    ned_m: np.ndarray  # north, east, down in the world's frame (every simulator shares it)


def read_track(path: Path, projection: LocalProjection) -> Track:
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    north, east = projection.project_arrays(
        np.array([r["lat"] for r in rows]), np.array([r["lon"] for r in rows])
    )
    down = -np.array([r["alt_amsl"] for r in rows])
    return Track(np.array([r["wall_time_s"] for r in rows]), np.column_stack((north, east, down)))


@dataclass(frozen=True)
class Approach:
    closest_horizontal_m: float
    #: Their height difference at that moment.
    vertical_there_m: float
    #: The least height difference while within the horizontal minimum (inf: never within).
    closest_vertical_within_m: float
    #: Moments (samples of either track) with both minima broken at once.
    losses: int

    def __str__(self) -> str:
        return (
            f"closest {self.closest_horizontal_m:.1f} m apart ({self.vertical_there_m:.1f} m in "
            f"height); within the horizontal minimum, {self.closest_vertical_within_m:.1f} m "
            f"in height at the least; {self.losses} samples with both minima broken"
        )


def approach(a: Track, b: Track, horizontal_m: float, vertical_m: float) -> Approach:
    """The pair's closest approach over the time both logs cover: each track's samples
    against the other's position interpolated there, both ways round."""
    horizontal, vertical = [], []
    for one, other in ((a, b), (b, a)):
        inside = (one.wall_s >= other.wall_s[0]) & (one.wall_s <= other.wall_s[-1])
        times = one.wall_s[inside]
        there = np.column_stack(
            [np.interp(times, other.wall_s, other.ned_m[:, k]) for k in range(3)]
        )
        delta = one.ned_m[inside] - there
        horizontal.append(np.hypot(delta[:, 0], delta[:, 1]))
        vertical.append(np.abs(delta[:, 2]))
    h, v = np.concatenate(horizontal), np.concatenate(vertical)
    assert h.size > 100, "the truth logs hardly overlap"
    close = h < horizontal_m
    return Approach(
        closest_horizontal_m=float(h.min()),
        vertical_there_m=float(v[np.argmin(h)]),
        closest_vertical_within_m=float(v[close].min()) if close.any() else math.inf,
        losses=int(np.count_nonzero(close & (v < vertical_m))),
    )


@pytest.fixture
async def system(tmp_path: Path) -> AsyncIterator[System]:
    async with System(tmp_path, speed=FLEET_SPEED) as s:
        yield s


@pytest.mark.timeout(TEST_TIMEOUT_S)
async def test_four_vehicles_deliver_at_once_through_dispatch_and_keep_separation(
    system: System, gcs: GcsProcess
) -> None:
    origin = World.load(DEFAULT_WORLD_PATH).origin
    projection = LocalProjection.at(origin)
    logs = {name: system.root / f"truth-{name}.jsonl" for name in LAYOUT}
    drones: dict[str, Drone] = dict(
        zip(
            LAYOUT,
            await asyncio.gather(
                *(
                    launch(
                        system,
                        gcs,
                        f"fleet-{name}",
                        home=at(projection, leg.home_ne_m, origin.alt_amsl),
                        # Position landings on pads without markers: with the receiver's
                        # noise one lands 0.5 m off now and then and the drop is a no-go.
                        # The subject here is dispatch and separation, not the landing.
                        sim_args=[
                            *("--no-camera", "--gps-noise", "0", "--gps-drift", "0"),
                            *("--truth-log", str(logs[name])),
                        ],
                        camera=None,
                    )  # fmt: skip
                    for name, leg in LAYOUT.items()
                )
            ),
            strict=True,
        )
    )
    api = gcs.api

    # Four queued parcels to four pads without markers.
    parcels: dict[str, int] = {}
    for name, leg in LAYOUT.items():
        pad = await api.call(
            "POST",
            "/api/pads",
            json={
                "name": f"pad {name}",
                "position": at(projection, leg.pad_ne_m, origin.alt_amsl).model_dump(),
                "has_marker": False,
            },
        )
        parcel = await api.create_parcel(destination_pad_id=pad["id"], priority=leg.priority)
        parcels[name] = parcel["id"]

    plan = await api.call("POST", "/api/dispatch/plan", json={}, client=api.operator)
    assert plan["unplaced"] == [], plan
    chosen = {a["parcel_id"]: a["vehicle_id"] for a in plan["assignments"]}
    assert chosen == {parcels[n]: drones[n].vehicle.id for n in LAYOUT}, plan
    applied = await api.call(
        "POST",
        "/api/dispatch/apply",
        json={"assignments": [{"parcel_id": p, "vehicle_id": v} for p, v in chosen.items()]},
        client=api.operator,
    )
    delivery = {
        name: did for name, did in zip(LAYOUT, applied["delivery_ids"], strict=True)
    }  # apply answers in the order asked: LAYOUT's

    for name in ("a", "c", "d"):
        await api.start_delivery(delivery[name])
    # B's route crosses A's: refused while A flies, with the earliest start clear of it.
    start_b = f"/api/deliveries/{delivery['b']}/start"
    refused = await api.operator.post(start_b, params={"earliest": "true"})
    assert refused.status_code == 409, refused.text
    assert refused.json()["other_delivery_id"] == delivery["a"], refused.json()
    assert "earliest_start_at" in refused.json(), refused.json()
    refusals = 1

    async def b_started() -> bool:
        nonlocal refusals
        r = await api.operator.post(start_b)
        if r.status_code == 409:
            assert r.json()["other_delivery_id"] == delivery["a"], r.json()
            refusals += 1
            return False
        assert r.status_code == 202, r.text
        return True

    everyone = [gcs.process, *(p for d in drones.values() for p in d.processes)]
    deadline = time.monotonic() + FLEET_TIMEOUT_S  # both waits share it
    await wait_until("B's start to be accepted", b_started, FLEET_TIMEOUT_S, everyone, 1.0)
    a_then = await api.get_delivery(delivery["a"])
    assert a_then["status"] in ENDED, "B started while A was still under way"

    done = dict(
        zip(
            LAYOUT,
            await asyncio.gather(
                *(
                    api.wait_delivery(
                        delivery[name],
                        lambda d: d["status"] in ENDED,
                        f"{name}'s delivery to end",
                        deadline - time.monotonic(),
                        drones[name].processes,
                    )
                    for name in LAYOUT
                )
            ),
            strict=True,
        )
    )
    for name, d in done.items():
        assert (d["status"], d["parcel"]["status"]) == ("completed", "delivered"), story(d)
        assert "hold" not in states(d), f"{name} held: separation lost?\n{story(d)}"
        assert_events_once_and_complete(d)
    assert done["b"]["started_at"] >= done["a"]["ended_at"], (done["a"], done["b"])

    # The truth: stop the simulators (their logs are complete once they close) and compare.
    await asyncio.gather(
        *(d.autopilot.process.stop() for d in drones.values() if d.autopilot.process)
    )
    settings = Settings()
    tracks = {name: read_track(path, projection) for name, path in logs.items()}
    report = []
    for first, second in itertools.combinations(LAYOUT, 2):
        pair = approach(
            tracks[first],
            tracks[second],
            settings.separation_horizontal_m,
            settings.separation_vertical_m,
        )
        report.append(f"{first}-{second}: {pair}")
        assert pair.losses == 0, f"{first} and {second} lost separation: {pair}"
    print("closest approaches (truth):", *report, f"B refused {refusals} time(s)", sep="\n  ")
