"""Scenarios 2 and 6: operator commands mid-flight, and a mode change from outside the agent."""

from __future__ import annotations

import asyncio
from typing import Any

from pymavlink import mavutil

from tests.support.system import GcsProcess, System

from .conftest import (
    FLIGHT_TIMEOUT_S,
    Drone,
    horizontal,
    launch,
    nav_state_reached,
    pilot_link,
    settled_drift_m,
    story,
    truth,
)

PX4_MAIN_AUTO = 4
PX4_AUTO_RTL = 5
#: "A little way along the first leg": this far from home.
ALONG_M = 5.0


async def moved(drone: Drone, start: list[float], metres: float, within_s: float) -> bool:
    """Whether the vehicle gets ``metres`` (horizontally) from ``start`` within ``within_s``."""
    deadline = asyncio.get_running_loop().time() + within_s
    while asyncio.get_running_loop().time() < deadline:
        if horizontal((await truth(drone.autopilot))["position_ned_m"], start) > metres:
            return True
        await asyncio.sleep(0.05)
    return False


async def on_the_ground(drone: Drone, within_s: float = 10.0) -> dict[str, Any]:
    """The vehicle once it is on the ground (an autopilot's own landed state can lag the agent's)."""
    deadline = asyncio.get_running_loop().time() + within_s
    while not (t := await truth(drone.autopilot))["on_ground"]:
        assert asyncio.get_running_loop().time() < deadline, f"still in the air: {t}"
        await asyncio.sleep(0.05)
    return t


async def enroute(gcs: GcsProcess, drone: Drone) -> tuple[dict[str, Any], list[float]]:
    """A delivery started and a little way along its first leg; and where it took off.

    Where it took off is its home: an external autopilot's local frame keeps the origin it booted
    at while its home moves to wherever it last armed (tests run one after another on it).
    """
    home = (await truth(drone.autopilot))["position_ned_m"]
    delivery = await gcs.api.plan_delivery(drone.vehicle.id, drone.route)
    await gcs.api.start_delivery(delivery["id"])
    await gcs.api.wait_agent_state(delivery["id"], "enroute", 60, drone.processes)
    assert await moved(drone, home, ALONG_M, 60), "it never left home"
    return delivery, home


async def test_hold_resume_return_home_and_land_now(system: System, gcs: GcsProcess) -> None:
    """Also against an external autopilot (``SKYDROP_E2E_AUTOPILOT``), seen through its telemetry."""
    drone = await launch(system, gcs, "drone-1", external_ok=True)
    delivery, home = await enroute(gcs, drone)
    did = delivery["id"]

    hold = await gcs.api.command(did, "hold")
    assert hold["status"] == "pending"
    await gcs.api.wait_agent_state(did, "hold", 20, drone.processes)
    drift = await settled_drift_m(drone, 10.0)
    assert drift < 2.0, f"drifted {drift:.2f} m while holding"

    await gcs.api.command(did, "resume")
    await gcs.api.wait_agent_state(did, "enroute", 20, drone.processes)
    moving_from = (await truth(drone.autopilot))["position_ned_m"]
    assert await moved(drone, moving_from, 1.0, 10.0), "not flying again"

    await gcs.api.command(did, "return_home")
    done = await gcs.api.wait_delivery(
        did,
        lambda d: d["status"] == "returned",
        "the recalled delivery home",
        FLIGHT_TIMEOUT_S,
        drone.processes,
    )
    assert done["parcel"]["status"] == "returned"
    at_home = await on_the_ground(drone)
    assert horizontal(at_home["position_ned_m"], home) < 3.0, at_home
    assert not at_home.get("releases")  # the parcel stays on board (the sim knows)
    assert [c["status"] for c in done["commands"]] == ["succeeded"] * 4

    # From the pad again: land now lands where it is and ends the delivery.
    second, home = await enroute(gcs, drone)
    where = (await truth(drone.autopilot))["position_ned_m"]
    await gcs.api.command(second["id"], "land")
    ended = await gcs.api.wait_delivery(
        second["id"],
        lambda d: d["status"] == "aborted",
        "the landing",
        FLIGHT_TIMEOUT_S,
        drone.processes,
    )
    down = await on_the_ground(drone)
    assert horizontal(down["position_ned_m"], where) < 12.0  # where it was, not home or the roof
    assert horizontal(down["position_ned_m"], home) > ALONG_M
    assert [c["action"] for c in ended["commands"]] == ["start", "land"]


def send_rtl(pilot: Any) -> None:
    """PX4 custom mode AUTO.RTL, as a pilot (or, to the agent alike, a failsafe) switches to it."""
    pilot.mav.command_long_send(
        pilot.target_system, 1, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 0,
        mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, PX4_MAIN_AUTO, PX4_AUTO_RTL, 0, 0, 0, 0,
    )  # fmt: skip


async def landed_by_rtl(drone: Drone) -> dict[str, Any]:
    """The autopilot's return to launch, left alone, down to the ground; the truth there. From
    the return on: an external autopilot's heartbeat on its GCS link comes at 1 Hz."""
    t = await nav_state_reached(drone, "AUTO_RTL")
    modes = set()
    while not t["on_ground"]:
        modes.add(t["nav_state"])
        await asyncio.sleep(0.1)
        t = await truth(drone.autopilot)
    assert modes <= {"AUTO_RTL", "AUTO_LAND"}, modes
    return t


async def test_mode_change_from_a_second_mavlink_client_makes_the_agent_yield(
    system: System, gcs: GcsProcess
) -> None:
    """Also against an external autopilot, whose GCS link the observer holds."""
    drone = await launch(system, gcs, "drone-1", external_ok=True)
    async with pilot_link(drone) as pilot:
        delivery, home = await enroute(gcs, drone)
        send_rtl(pilot)
        held = await gcs.api.wait_agent_state(delivery["id"], "hold", 20, drone.processes)
        [change] = [e for e in held["events"] if e["kind"] == "external_mode_change"]
        assert change["body"]["flight_mode"] == "RETURN_TO_LAUNCH"
        # The agent does not fight it: the autopilot stays in its return until it has landed at home.
        t = await landed_by_rtl(drone)
        assert horizontal(t["position_ned_m"], home) < 3.0
        ended = await gcs.api.wait_delivery(
            delivery["id"],
            lambda d: d["status"] == "aborted",
            "the delivery to end",
            60,
            drone.processes,
        )
        assert ended["parcel"]["status"] != "delivered"


async def test_home_stays_the_base_for_back_to_back_deliveries(
    system: System, gcs: GcsProcess
) -> None:
    """PX4 makes home where it arms, the roof on the way back: the agent sets dp_1 back. So the
    next delivery starts from dp_1 without an autopilot reboot, and on its return leg a return
    the autopilot makes by itself (here a second client's, as a datalink or battery failsafe
    would switch to it) lands at dp_1, not on the roof."""
    drone = await launch(system, gcs, "drone-1", external_ok=True)
    home = (await truth(drone.autopilot))["position_ned_m"]
    first = await gcs.api.plan_delivery(drone.vehicle.id, drone.route)
    await gcs.api.start_delivery(first["id"])
    done = await gcs.api.wait_delivery(
        first["id"],
        lambda d: d["status"] in ("completed", "returned", "aborted", "failed"),
        "the first delivery to end",
        FLIGHT_TIMEOUT_S,
        drone.processes,
    )
    assert done["status"] in ("completed", "returned"), story(done)
    at_base = await on_the_ground(drone)
    assert horizontal(at_base["position_ned_m"], home) < 3.0, at_base

    async with pilot_link(drone) as pilot:
        second = await gcs.api.plan_delivery(drone.vehicle.id, drone.route)
        await gcs.api.start_delivery(second["id"])
        await gcs.api.wait_agent_state(second["id"], "returning", FLIGHT_TIMEOUT_S, drone.processes)
        roof = (await truth(drone.autopilot))["position_ned_m"]
        assert await moved(drone, roof, ALONG_M, 60), "it never left the roof"
        checks = [
            e["body"]
            for e in (await gcs.api.get_delivery(second["id"]))["events"]
            if e["kind"] == "preflight"
        ]
        assert checks and all(c["go"] for c in checks), checks
        send_rtl(pilot)
        t = await landed_by_rtl(drone)
        assert horizontal(t["position_ned_m"], home) < 3.0, t
