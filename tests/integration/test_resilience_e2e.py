"""Scenarios 3, 4, 5 and 7: link cut, GCS restart, agent restart, two vehicles at once.

The first three also run against an external autopilot (``SKYDROP_E2E_AUTOPILOT``, see
conftest.py), seen through its own telemetry; two vehicles need two simulators.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import pytest

from skydrop_contracts.geo import GeoPoint, LocalProjection
from tests.support.system import GcsProcess, System, default_route
from tests.support.tcp_proxy import TcpProxy

from .conftest import (
    FLIGHT_TIMEOUT_S,
    SPEED,
    assert_events_once_and_complete,
    horizontal,
    launch,
    nav_state_reached,
    settled_drift_m,
    states,
    story,
    truth,
)

ENDED = ("completed", "returned", "aborted", "failed")


async def test_link_cut_for_20_s_mid_flight_loses_no_event(system: System, gcs: GcsProcess) -> None:
    proxy = await TcpProxy.start("127.0.0.1", gcs.port)
    try:
        drone = await launch(system, gcs, "drone-1", proxy=proxy, external_ok=True)
        delivery = await gcs.api.plan_delivery(drone.vehicle.id, drone.route)
        await gcs.api.start_delivery(delivery["id"])
        await gcs.api.wait_agent_state(delivery["id"], "enroute", 60, drone.processes)
        proxy.cut()
        at_cut = (await truth(drone.autopilot))["position_ned_m"]
        await asyncio.sleep(20.0)
        flown = await truth(drone.autopilot)
        # Only the simulator counts releases; on any autopilot the vehicle flew on.
        assert flown.get("releases") or horizontal(flown["position_ned_m"], at_cut) > 10.0, (
            "the delivery stopped while the link was down"
        )
        proxy.restore()

        def ended_and_resynced(d: dict[str, Any]) -> bool:
            # The "restored" event is made on reconnect, after the backlog: wait for it too.
            return d["status"] in ENDED and sum(e["kind"] == "gcs_link" for e in d["events"]) >= 2

        done = await gcs.api.wait_delivery(
            delivery["id"],
            ended_and_resynced,
            "the delivery to end and the link to resync",
            FLIGHT_TIMEOUT_S,
            drone.processes,
        )
    finally:
        await proxy.close()
    assert done["status"] == "completed", story(done)
    assert_events_once_and_complete(done)
    links = [e["body"] for e in done["events"] if e["kind"] == "gcs_link"]
    assert [b["connected"] for b in links] == [False, True]
    assert links[1]["down_s"] >= 19.0


async def test_gcs_restart_mid_delivery_loses_nothing(system: System, gcs: GcsProcess) -> None:
    drone = await launch(system, gcs, "drone-1", external_ok=True)
    delivery = await gcs.api.plan_delivery(drone.vehicle.id, drone.route)
    await gcs.api.start_delivery(delivery["id"])
    await gcs.api.wait_agent_state(delivery["id"], "enroute", 60, drone.processes)
    await gcs.restart(downtime_s=3.0)
    done = await gcs.api.wait_delivery(
        delivery["id"],
        lambda d: d["status"] in ENDED,
        "the delivery to end",
        FLIGHT_TIMEOUT_S,
        drone.processes,
    )
    assert (done["status"], done["parcel"]["status"]) == ("completed", "delivered"), story(done)
    assert_events_once_and_complete(done)


async def test_agent_restart_mid_flight_holds_and_reports(system: System, gcs: GcsProcess) -> None:
    drone = await launch(system, gcs, "drone-1", external_ok=True)
    delivery = await gcs.api.plan_delivery(drone.vehicle.id, drone.route)
    await gcs.api.start_delivery(delivery["id"])
    await gcs.api.wait_agent_state(delivery["id"], "enroute", 60, drone.processes)
    await system.restart_agent(drone.agent, crash=True)
    held = await gcs.api.wait_agent_state(delivery["id"], "hold", 60, drone.processes)
    warning = [e for e in held["events"] if e["kind"] == "warning" and "restarted" in e["message"]]
    assert warning, [e["message"] for e in held["events"]][-5:]
    await nav_state_reached(drone, "AUTO_LOITER")
    drift = await settled_drift_m(drone, 5.0)
    assert drift < 2.0, f"drifted {drift:.2f} m while holding after the restart"
    await gcs.api.command(delivery["id"], "resume")
    done = await gcs.api.wait_delivery(
        delivery["id"],
        lambda d: d["status"] in ENDED,
        "the delivery to end",
        FLIGHT_TIMEOUT_S,
        drone.processes,
    )
    assert done["status"] == "completed", story(done)
    assert_events_once_and_complete(done)


B_HOME_NE_M = (-10.0, -80.0)
#: Two simulators and two agents share the two cores. At speed 5 vehicle A's vision
#: landing, starved, was seen holding and climbing over its roof pad for a minute and landing
#: up to 4 m off, at either landing gain: each wall-clock stall is five times as long in the
#: vehicle's time. At the fleet scenario's speed both deliveries fly as one alone does.
PAIR_SPEED = min(SPEED, 2.5)
PAIR_TIMEOUT_S = FLIGHT_TIMEOUT_S * SPEED / PAIR_SPEED


@pytest.fixture
async def pair_system(tmp_path: Path) -> AsyncIterator[System]:
    async with System(tmp_path, speed=PAIR_SPEED) as s:
        yield s


@pytest.mark.timeout(2 * PAIR_TIMEOUT_S + 180.0)
async def test_two_vehicles_deliver_at_once_without_cross_talk(pair_system: System) -> None:
    system = pair_system
    gcs = await system.start_gcs()
    route_a = default_route()
    home_a = route_a[0]
    proj = LocalProjection.at(home_a)

    def at(north_m: float, east_m: float, alt_amsl: float) -> GeoPoint:
        lat, lon = proj.reproject(north_m, east_m)
        return GeoPoint(lat=lat, lon=lon, alt_amsl=alt_amsl)

    # Flying at once, their routes stay apart by more than the GCS's deconfliction volumes (a
    # shared roof would be a 409 at the second start): B goes west from its own pad.
    home_b = at(B_HOME_NE_M[0], B_HOME_NE_M[1], home_a.alt_amsl)
    route_b = [home_b, at(-10.0, -120.0, route_a[1].alt_amsl), at(-10.0, -160.0, home_a.alt_amsl)]
    # The default world has no pads on B's route: B lands by position, without a camera, and
    # with no GPS error, or its drop (0.5 m from the point) would be a no-go whenever the error
    # passed that (0.75 m in one run).
    exact_gps = ["--gps-noise", "0", "--gps-drift", "0"]
    a, b = await asyncio.gather(
        launch(system, gcs, "drone-a"),
        launch(system, gcs, "drone-b", home=home_b, sim_args=exact_gps, camera=None),
    )
    da = await gcs.api.plan_delivery(a.vehicle.id, route_a)
    db = await gcs.api.plan_delivery(b.vehicle.id, route_b)
    await gcs.api.start_delivery(da["id"])
    await gcs.api.start_delivery(db["id"])
    await gcs.api.wait_agent_state(db["id"], "enroute", 60, b.processes)
    await gcs.api.command(db["id"], "hold")
    await gcs.api.wait_agent_state(db["id"], "hold", 20, b.processes)
    flying_a = await gcs.api.wait_delivery(
        da["id"],
        lambda d: (
            d["agent_state"]
            in ("approach", "precision_landing", "position_landing", "landed", "releasing")
        ),
        "A to reach the roof",
        PAIR_TIMEOUT_S,
        a.processes,
    )
    assert "hold" not in states(flying_a)  # B's hold never reached A
    await gcs.api.command(db["id"], "resume")
    done_a, done_b = await asyncio.gather(
        gcs.api.wait_delivery(
            da["id"], lambda d: d["status"] in ENDED, "A to end", PAIR_TIMEOUT_S, a.processes
        ),
        gcs.api.wait_delivery(
            db["id"], lambda d: d["status"] in ENDED, "B to end", PAIR_TIMEOUT_S, b.processes
        ),
    )
    assert done_a["status"] == "completed", story(done_a)
    assert done_b["status"] == "completed", story(done_b)
    assert [c["action"] for c in done_a["commands"]] == ["start"]
    assert [c["action"] for c in done_b["commands"]] == ["start", "hold", "resume"]
    assert "hold" not in states(done_a) and "hold" in states(done_b)
    for done in (done_a, done_b):
        assert_events_once_and_complete(done)
    # Each track starts on its own pad: telemetry of one vehicle never lands in the other's delivery.
    first_a, first_b = done_a["track"][0], done_b["track"][0]
    assert math.hypot(*proj.project(first_a["lat"], first_a["lon"])) < 8.0
    bn, be = proj.project(first_b["lat"], first_b["lon"])
    assert math.hypot(bn - B_HOME_NE_M[0], be - B_HOME_NE_M[1]) < 8.0
    assert not any(
        math.hypot(*proj.project(t["lat"], t["lon"])) < 3.0 and t["alt_amsl"] < home_a.alt_amsl + 1
        for t in done_b["track"]
    )
