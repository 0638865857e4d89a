"""Part 3 of issue 25 end to end: the vehicle breaches its fence in flight and PX4 acts.

The fence goes on board once, with the mission (``assign_delivery.fence``), and the GCS
puts there only zones the route does not cross: a keep-out zone added in flight never
reaches the vehicle, and PX4's straight-line return is the only flight the agent commands
off the route. So the breach here is one the system meets in the field: the keep-in
operating area holds the whole route and goes up as an inclusion fence; en route a pilot on
a second ground station sends a "go to" (DO_REPOSITION) to a point outside it. The agent
yields to the outside mode change; PX4's fence stops the vehicle where it crossed the edge
(the agent's default GF_ACTION 2, Hold: PX4 repositions to where the breach was seen) and
the agent reports ``geofence_breach`` naming the area. The operator then sends it home: the
delivery ends ``returned`` with the parcel on board.
"""

from __future__ import annotations

import asyncio
import math
from typing import Any

from pymavlink import mavutil

from skydrop_contracts.geo import GeoPoint, LocalProjection
from tests.support.system import GcsProcess, System

from .conftest import (
    FLIGHT_TIMEOUT_S,
    horizontal,
    kinds,
    launch,
    nav_state_reached,
    pilot_link,
    states,
    story,
    truth,
)

AREA = "operating area"
#: The keep-in area around the demo's route (home (0, 0), dp_2 (42, 22), dp_n (85, 85)),
#: north/east metres from home: its west edge 70 m west of the home pad.
WEST_EDGE_E_M = -70.0
AREA_NE_M = ((-40.0, WEST_EDGE_E_M), (-40.0, 130.0), (130.0, 130.0), (130.0, WEST_EDGE_E_M))
#: The pilot's "go to": 180 m beyond the west edge, 35 m up. Farther than NAV_ACC_RAD +
#: NAV_LOITER_RAD (82 m) from the edge: nearer, PX4's Hold counts the go-to's point as a loiter
#: it is established on and flies on to it (checked on PX4 SITL). Above PX4's RTL_RETURN_ALT (30 m)
#: the return starts home at once: below it, PX4's return first climbs where it holds, on the
#: edge, and as the estimate wanders back in and out PX4 sees a new breach and holds again
#: (PX4 main: the breach clears when the position is back inside, the next crossing is new).
TARGET_NE_M = (40.0, -250.0)
TARGET_UP_M = 35.0
BREACH_TEXT = "Geofence: approaching or outside geofence"
GF_ACTION_HOLD = 2  # the agent's default fence.breach_action


def keep_in_area(home: GeoPoint) -> dict[str, Any]:
    proj = LocalProjection.at(home)
    vertices = [dict(zip(("lat", "lon"), proj.reproject(n, e), strict=True)) for n, e in AREA_NE_M]
    return {
        "name": AREA,
        "reason": "the site's approved operating area",
        "kind": "keep_in",
        "geometry": {"type": "polygon", "vertices": vertices},
        "floor_amsl_m": 0.0,
        "ceiling_amsl_m": 400.0,
    }


def send_goto(pilot: Any, lat: float, lon: float, alt_amsl_m: float) -> None:
    """DO_REPOSITION as QGroundControl's "Go to location" sends it (switch to Hold, fly
    there at the default speed), at an altitude AMSL."""
    pilot.mav.command_int_send(
        pilot.target_system, 1, mavutil.mavlink.MAV_FRAME_GLOBAL,
        mavutil.mavlink.MAV_CMD_DO_REPOSITION, 0, 0,
        -1, mavutil.mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, math.nan,
        int(lat * 1e7), int(lon * 1e7), alt_amsl_m,
    )  # fmt: skip


async def braked(autopilot: Any, within_s: float = 60.0) -> dict[str, Any]:
    """The truth once the vehicle has come to rest in the air, after a second of simulated time
    below 0.3 m/s (waits on the simulator's clock, not the wall's)."""
    deadline = asyncio.get_running_loop().time() + within_s
    still_since: float | None = None
    while True:
        t = await truth(autopilot)
        assert asyncio.get_running_loop().time() < deadline, f"never came to rest: {t}"
        if math.hypot(*t["velocity_ned_m_s"][:2]) < 0.3:
            still_since = t["time_s"] if still_since is None else still_since
            if t["time_s"] - still_since >= 1.0:
                return t
        else:
            still_since = None
        await asyncio.sleep(0.05)


async def test_a_pilot_flying_out_of_the_operating_area_is_stopped_by_px4s_fence(
    system: System, gcs: GcsProcess
) -> None:
    drone = await launch(system, gcs, "drone-fence", sim_args=["--no-camera"], camera=None)
    home = drone.route[0]
    await gcs.api.call("POST", "/api/zones", json=keep_in_area(home), client=gcs.api.operator)
    delivery = await gcs.api.plan_delivery(drone.vehicle.id, drone.route)
    await gcs.api.start_delivery(delivery["id"])
    did = delivery["id"]
    await gcs.api.wait_agent_state(did, "enroute", 60, drone.processes)
    assert (await truth(drone.autopilot))["geofence"]["areas"] == 1  # the keep-in area on board

    proj = LocalProjection.at(home)
    async with pilot_link(drone) as pilot:
        send_goto(pilot, *proj.reproject(*TARGET_NE_M), home.alt_amsl + TARGET_UP_M)
        breached = await gcs.api.wait_delivery(
            did,
            lambda d: "geofence_breach" in kinds(d) and d.get("agent_state") == "hold",
            "the breach reported and the agent holding",
            FLIGHT_TIMEOUT_S,
            drone.processes,
        )

    # The simulator's truth: one breach of the inclusion area, PX4's Hold where it was seen.
    t = await braked(drone.autopilot)
    # Held just past the edge, the estimate's noise can take it in and out again: PX4 sees
    # each new crossing as a breach and holds again, where it is.
    seen, *again = t["geofence"]["breaches"]
    for b in (seen, *again):
        assert (b["what"], b["action"]) == ("inclusion", GF_ACTION_HOLD), b
    assert t["nav_state"] == "AUTO_LOITER" and not t["on_ground"], t
    breach_ne = proj.project(seen["lat"], seen["lon"])
    assert abs(breach_ne[1] - WEST_EDGE_E_M) < 5.0, breach_ne  # seen at the edge
    assert horizontal(t["position_ned_m"], list(breach_ne)) < 5.0, (t, breach_ne)
    assert horizontal(t["position_ned_m"], list(TARGET_NE_M)) > 60.0  # not at the pilot's goal
    # It stays there: PX4 holds, and the agent does not command over PX4's failsafe.
    start = t["position_ned_m"]
    await asyncio.sleep(2.0)
    t = await truth(drone.autopilot)
    assert horizontal(t["position_ned_m"], start) < 2.0 and t["nav_state"] == "AUTO_LOITER", t

    # The GCS holds the event, with what PX4 said, its action and the zone it broke.
    event = next(e for e in breached["events"] if e["kind"] == "geofence_breach")
    body = event["body"]
    assert body["text"] == BREACH_TEXT and body["gf_action"] == GF_ACTION_HOLD, body
    assert body["zones"] == [AREA], body
    assert AREA in event["message"], event
    at = proj.project(body["lat_deg"], body["lon_deg"])
    assert at[1] < WEST_EDGE_E_M + 5.0, at
    assert states(breached)[-1] == "hold", story(breached)

    # The operator sends it home: PX4's return (straight back, inside the area), landed.
    recalled_s = (await truth(drone.autopilot))["time_s"]
    await gcs.api.command(did, "return_home")
    await nav_state_reached(drone, "AUTO_RTL", within_s=20.0)
    done = await gcs.api.wait_delivery(
        did,
        lambda d: d["status"] in ("completed", "returned", "aborted", "failed"),
        "the delivery to end",
        FLIGHT_TIMEOUT_S,
        drone.processes,
    )
    assert (done["status"], done["parcel"]["status"]) == ("returned", "returned"), story(done)
    assert states(done)[-2:] == ["return_home", "completed"], story(done)
    t = await truth(drone.autopilot)
    assert t["on_ground"] and horizontal(t["position_ned_m"], [0.0, 0.0]) < 3.0, t
    assert not t.get("releases"), t  # the parcel never left the vehicle
    home_way = [b for b in t["geofence"]["breaches"] if b["time_s"] > recalled_s]
    assert not home_way, t["geofence"]  # the way home stayed inside the area
    assert "error" not in kinds(done), story(done)
    assert all(p.running for p in drone.processes), "a process died"
