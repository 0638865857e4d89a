"""The agent's side of the fence and of obstacles ahead, on the kinematic vehicle: the fence
goes up before the mission, a breach is reported and PX4's action followed, an obstacle in
the way stops the vehicle and the policy decides what follows; OBSTACLE_DISTANCE as read."""

from __future__ import annotations

import asyncio
import json
import math

from drone_agent.vehicle.base import FlightMode
from drone_agent.vehicle.obstacle_sensor import ObstacleScan
from skydrop_contracts.enums import AgentState as S
from skydrop_contracts.enums import CommandAction as A
from skydrop_contracts.enums import EventKind as K
from skydrop_contracts.link import FencePoint, FenceZone

from ..conftest import Flight, assignment
from .test_controller import fly_to

KEEP_OUT = FenceZone(
    name="helipad", inclusion=False, center=FencePoint(lat=36.39, lon=127.37), radius_m=30.0
)


def obstacle_distance(sectors: dict[int, int], frame: int = 12, max_cm: int = 5000) -> str:
    distances = [65535] * 72
    for i, cm in sectors.items():
        distances[i] = cm
    return json.dumps(
        {
            "distances": distances,
            "increment": 5,
            "increment_f": 5.0,
            "angle_offset": 0.0,
            "min_distance": 20,
            "max_distance": max_cm,
            "frame": frame,
        }
    )


def test_obstacle_distance_sectors_read_as_px4_defines_them() -> None:
    scan = ObstacleScan.parse(obstacle_distance({0: 2500, 1: 5001, 71: 10, 2: 4000}), 0.0)
    assert scan is not None
    assert scan.distances_m[:3] == (25.0, None, 40.0)  # max_distance + 1: nothing in range
    assert scan.distances_m[71] == 0.2  # below the minimum: as close as it can tell
    assert scan.distances_m[10] is None  # UINT16_MAX: no reading
    heading = math.radians(90.0)  # body frame: sector 0 is the nose
    nearest = scan.nearest_in_corridor(heading, heading, half_width_m=10.0)
    assert nearest is not None and nearest.distance_m == 0.2
    # Sector 2 (10° right, 40 m) is 6.9 m aside the course: in a 10 m corridor, not a 5 m one.
    north = ObstacleScan.parse(obstacle_distance({2: 4000}, frame=1), 0.0)  # north-aligned
    assert north is not None
    assert north.nearest_in_corridor(0.0, 0.0, 10.0) is not None
    assert north.nearest_in_corridor(0.0, 0.0, 5.0) is None
    assert north.nearest_in_corridor(0.0, math.pi, 10.0) is None  # behind: not in the way
    assert ObstacleScan.parse('{"distances": []}', 0.0) is None
    assert ObstacleScan.parse(obstacle_distance({}, frame=7), 0.0) is None


async def test_the_fence_goes_up_with_gf_action_before_the_mission(flight: Flight) -> None:
    await flight.assign(assignment().model_copy(update={"fence": [KEEP_OUT]}))
    await flight.wait_state(S.READY)
    assert flight.vehicle.fence == [KEEP_OUT] and flight.vehicle.gf_action == 2
    calls = flight.vehicle.calls
    assert calls.index("upload_fence") < calls.index("upload_mission")
    [uploaded] = await flight.bodies(K.MISSION_UPLOADED)
    assert uploaded["fence_zones"] == 1 and uploaded["gf_action"] == 2


async def test_a_fence_the_vehicle_refuses_refuses_the_delivery_and_keeps_the_mission(
    flight: Flight,
) -> None:
    flight.vehicle.refuse.add("upload_fence")
    await flight.assign(assignment().model_copy(update={"fence": [KEEP_OUT]}))
    await flight.wait_state(S.FAILED)
    assert "upload_mission" not in flight.vehicle.calls
    assert any("geofence upload failed" in e.message for e in await flight.events())


async def test_a_breach_is_reported_and_the_agent_follows_px4s_hold(flight: Flight) -> None:
    await fly_to(flight, S.ENROUTE)
    flight.vehicle.report_breach(FlightMode.HOLD)  # GF_ACTION 2: PX4 holds
    await flight.wait_state(S.HOLD)
    [breach] = await flight.bodies(K.GEOFENCE_BREACH)
    assert breach["gf_action"] == 2 and breach["text"].startswith("Geofence:")
    assert breach["zones"] == []  # no fence assigned: no zone to name
    assert K.EXTERNAL_MODE_CHANGE not in await flight.kinds()  # one story: the breach
    calls = len(flight.vehicle.calls)
    await asyncio.sleep(0.6)
    assert flight.vehicle.calls[calls:] == []  # it does not command over PX4's failsafe


async def test_an_obstacle_in_the_way_holds_the_vehicle_until_the_operator_decides(
    flight: Flight,
) -> None:
    await fly_to(flight, S.ENROUTE)
    # Surrounded at 25 m (north-aligned sectors), whichever way it is going.
    everywhere = obstacle_distance(dict.fromkeys(range(72), 2500), frame=1)
    flight.vehicle.obstacles = ObstacleScan.parse(everywhere, 0.0)
    await flight.wait_state(S.HOLD)
    [seen] = await flight.bodies(K.OBSTACLE_DETECTED)
    assert seen["distance_m"] == 25.0 and seen["policy"] == "hold"
    assert flight.vehicle.mode is FlightMode.HOLD
    assert (await flight.command(A.RETURN_HOME)).ok
    await flight.wait_state(S.COMPLETED)


async def test_an_obstacle_beyond_the_stop_distance_is_not_in_the_way(
    flight: Flight,
) -> None:
    await fly_to(flight, S.ENROUTE)
    # Everywhere 45 m away: seen, but beyond the stop distance.
    far = obstacle_distance(dict.fromkeys(range(72), 4500), frame=1)
    flight.vehicle.obstacles = ObstacleScan.parse(far, 0.0)
    await flight.wait_state(S.COMPLETED, timeout_s=30.0)
    assert K.OBSTACLE_DETECTED not in await flight.kinds()
