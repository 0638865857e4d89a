"""Part 4 of issue 25 (the paper's §6): a mast no map shows stands on the route.

The simulated world holds an unmapped mast on the second leg; the GCS knows nothing of it
and accepts the route. The simulator's forward distance sensor sees it (OBSTACLE_DISTANCE),
the agent stops short, holds and reports ``obstacle_detected``; with the default policy
(``obstacles.policy = hold``) it waits for the operator, who sends it home. The simulator's
truth log shows the vehicle never came within the GCS's horizontal zone buffer (10 m) of it.
"""

from __future__ import annotations

import asyncio
import json
import math
from pathlib import Path

from drone_agent.sim.world import DEFAULT_WORLD_PATH
from skydrop_contracts.geo import GeoPoint, LocalProjection
from tests.support.system import GcsProcess, System, default_route

from .conftest import FLIGHT_TIMEOUT_S, kinds, states, story

BUFFER_M = 10.0  # the GCS's zone_horizontal_buffer_m and the agent's obstacles.clearance_m
MAST_RADIUS_M = 1.0


def mast_on_route(route: list[GeoPoint]) -> GeoPoint:
    """60 % along the leg from dp_2 to dp_n: in the way at cruise height."""
    a, b = route[1], route[2]
    return GeoPoint(
        lat=a.lat + 0.6 * (b.lat - a.lat), lon=a.lon + 0.6 * (b.lon - a.lon), alt_amsl=a.alt_amsl
    )


def world_with_mast(path: Path, mast: GeoPoint) -> Path:
    path.write_text(
        DEFAULT_WORLD_PATH.read_text()
        + f'\n[[obstacles]]\nname = "mast"\nshape = "cylinder"\nlat = {mast.lat}\n'
        f"lon = {mast.lon}\nradius_m = {MAST_RADIUS_M}\nheight_m = 60.0\n"
    )
    return path


async def test_an_unmapped_mast_on_the_route_stops_the_vehicle_short(
    system: System, gcs: GcsProcess
) -> None:
    route = default_route()
    mast = mast_on_route(route)
    log_path = system.root / "truth.jsonl"
    autopilot = await system.start_sim(
        "sim-mast",
        world=world_with_mast(system.root / "mast_world.toml", mast),
        extra=["--truth-log", str(log_path)],
    )
    vehicle = await gcs.api.add_vehicle("drone-mast")
    agent = await system.start_agent(vehicle, autopilot, gcs.agent_link_url)
    await gcs.api.wait_vehicle_online(vehicle.id)
    processes = [p for p in (autopilot.process, agent.process) if p is not None]

    delivery = await gcs.api.plan_delivery(vehicle.id, route)  # the GCS sees no obstacle: accepted
    await gcs.api.start_delivery(delivery["id"])
    held = await gcs.api.wait_delivery(
        delivery["id"],
        lambda d: "obstacle_detected" in kinds(d) and d.get("agent_state") == "hold",
        "the vehicle to hold short of the mast",
        FLIGHT_TIMEOUT_S,
        processes,
    )
    [seen] = [e for e in held["events"] if e["kind"] == "obstacle_detected"]
    body = seen["body"]
    assert body["policy"] == "hold" and BUFFER_M < body["distance_m"] <= 30.0, body
    proj = LocalProjection.at(route[0])
    n, e = proj.project(body["lat_deg"], body["lon_deg"])
    mast_n, mast_e = proj.project(mast.lat, mast.lon)
    to_mast = math.degrees(math.atan2(mast_e - e, mast_n - n)) % 360.0
    assert abs((body["bearing_deg"] - to_mast + 180.0) % 360.0 - 180.0) < 10.0, (body, to_mast)
    assert states(held)[-1] == "hold", story(held)

    # Holding: it waits for the operator, it does not creep on towards the mast.
    await asyncio.sleep(3.0)
    still = await gcs.api.get_delivery(delivery["id"])
    assert still["agent_state"] == "hold", story(still)

    await gcs.api.command(delivery["id"], "return_home")
    done = await gcs.api.wait_delivery(
        delivery["id"],
        lambda d: d["status"] in ("completed", "returned", "aborted", "failed"),
        "the delivery to end",
        FLIGHT_TIMEOUT_S,
        processes,
    )
    assert (done["status"], done["parcel"]["status"]) == ("returned", "returned"), story(done)
    assert states(done)[-2:] == ["return_home", "completed"], story(done)

    closest = math.inf
    for line in log_path.read_text().splitlines():
        truth = json.loads(line)
        [mast_truth] = truth["obstacles"]
        closest = min(closest, mast_truth["distance_m"])
    assert closest > BUFFER_M, f"the vehicle came {closest:.1f} m from the mast\n{story(done)}"
