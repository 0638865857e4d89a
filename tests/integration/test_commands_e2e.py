"""Scenarios 2 and 6: operator commands mid-flight, and a mode change from outside the agent."""

from __future__ import annotations

import asyncio
import math
from typing import Any

from pymavlink import mavutil

from tests.support.system import Gcs, System, default_route

from .conftest import FLIGHT_TIMEOUT_S, Drone, horizontal, launch, settled_drift_m, truth

PX4_MAIN_AUTO = 4
PX4_AUTO_RTL = 5


async def enroute(gcs: Gcs, drone: Drone) -> dict[str, Any]:
    delivery = await gcs.plan_delivery(drone.vehicle.id, default_route())
    await gcs.start(delivery["id"])
    await gcs.wait_agent_state(delivery["id"], "enroute", 60, drone.processes)
    await asyncio.sleep(0.6)  # a little way along the first leg
    return delivery


async def test_hold_resume_return_home_and_land_now(system: System, gcs: Gcs) -> None:
    drone = await launch(system, gcs, "drone-1")
    delivery = await enroute(gcs, drone)
    did = delivery["id"]

    hold = await gcs.command(did, "hold")
    assert hold["status"] == "pending"
    await gcs.wait_agent_state(did, "hold", 20, drone.processes)
    drift = await settled_drift_m(drone, 10.0)
    assert drift < 2.0, f"drifted {drift:.2f} m while holding"

    await gcs.command(did, "resume")
    await gcs.wait_agent_state(did, "enroute", 20, drone.processes)
    moving_from = (await truth(drone.autopilot))["position_ned_m"]
    await asyncio.sleep(0.5)
    assert (
        horizontal((await truth(drone.autopilot))["position_ned_m"], moving_from) > 1.0
    )  # flying again

    await gcs.command(did, "return_home")
    done = await gcs.wait_delivery(
        did,
        lambda d: d["status"] == "returned",
        "the recalled delivery home",
        FLIGHT_TIMEOUT_S,
        drone.processes,
    )
    assert done["parcel"]["status"] == "returned"
    at_home = await truth(drone.autopilot)
    assert (
        at_home["on_ground"]
        and math.hypot(*at_home["position_ned_m"][:2]) < 3.0
        and not at_home["releases"]
    )
    assert [c["status"] for c in done["commands"]] == ["succeeded"] * 4

    # From the pad again: land now lands where it is and ends the delivery.
    second = await enroute(gcs, drone)
    where = (await truth(drone.autopilot))["position_ned_m"]
    await gcs.command(second["id"], "land")
    ended = await gcs.wait_delivery(
        second["id"],
        lambda d: d["status"] == "aborted",
        "the landing",
        FLIGHT_TIMEOUT_S,
        drone.processes,
    )
    down = await truth(drone.autopilot)
    assert down["on_ground"]
    assert horizontal(down["position_ned_m"], where) < 12.0  # where it was, not home or the roof
    assert math.hypot(*down["position_ned_m"][:2]) > 5.0
    assert [c["action"] for c in ended["commands"]] == ["start", "land"]


async def test_mode_change_from_a_second_mavlink_client_makes_the_agent_yield(
    system: System, gcs: Gcs
) -> None:
    drone = await launch(system, gcs, "drone-1")
    assert drone.autopilot.gcs_port is not None
    pilot = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{drone.autopilot.gcs_port}", source_system=250, source_component=190
    )
    try:
        await asyncio.to_thread(pilot.wait_heartbeat, timeout=10)
        delivery = await enroute(gcs, drone)
        # A second GCS (or a pilot) sends the vehicle home: PX4 custom mode AUTO.RTL.
        pilot.mav.command_long_send(
            pilot.target_system, 1, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 0,
            mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, PX4_MAIN_AUTO, PX4_AUTO_RTL, 0, 0, 0, 0,
        )  # fmt: skip
        held = await gcs.wait_agent_state(delivery["id"], "hold", 20, drone.processes)
        [change] = [e for e in held["events"] if e["kind"] == "external_mode_change"]
        assert change["body"]["flight_mode"] == "RETURN_TO_LAUNCH"

        # The agent does not fight it: the autopilot stays in its return until it has landed at home.
        modes = set()
        while not (t := await truth(drone.autopilot))["on_ground"]:
            modes.add(t["nav_state"])
            await asyncio.sleep(0.1)
        assert modes <= {"AUTO_RTL", "AUTO_LAND"}, modes
        assert math.hypot(*t["position_ned_m"][:2]) < 3.0
        ended = await gcs.wait_delivery(
            delivery["id"],
            lambda d: d["status"] == "aborted",
            "the delivery to end",
            60,
            drone.processes,
        )
        assert ended["parcel"]["status"] != "delivered"
    finally:
        pilot.close()
