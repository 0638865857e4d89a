"""PX4's geofence in the simulator, through MAVSDK's geofence plugin as the agent uploads it:
the fence mission type (upload, download, clear, PX4's limits) and a breach with its action."""

from __future__ import annotations

import asyncio
import math
from typing import Any

import pytest
from mavsdk.asyncio.plugins.action.action import ActionAsync
from mavsdk.asyncio.plugins.geofence import FenceType, GeofenceAsync
from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync
from mavsdk.plugins.telemetry import FlightMode
from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.autopilot.geofence import BREACH_TEXT as BREACH
from drone_agent.sim.world import World
from drone_agent.vehicle.mavsdk import geofence
from skydrop_contracts.geo import LocalProjection
from skydrop_contracts.link import FencePoint, FenceZone
from tests.drone_agent.sim.conftest import SimHandle, mavsdk_system, sim_process
from tests.drone_agent.sim.flying import first, item, upload_mission, wait_altitude, wait_healthy

HOME = World.load().origin
PROJ = LocalProjection.at(HOME)


def at(north_m: float, east_m: float) -> FencePoint:
    lat, lon = PROJ.reproject(north_m, east_m)
    return FencePoint(lat=lat, lon=lon)


def square(north_m: float, east_m: float, half_m: float) -> list[FencePoint]:
    return [
        at(north_m + dn, east_m + de)
        for dn, de in ((half_m, half_m), (half_m, -half_m), (-half_m, -half_m), (-half_m, half_m))
    ]


KEEP_IN = FenceZone(name="area", inclusion=True, vertices=square(0, 0, 200))
KEEP_OUT = FenceZone(name="helipad", inclusion=False, center=at(40, 0), radius_m=10.0)


async def test_fence_uploads_downloads_and_clears(sim: SimHandle) -> None:
    async with mavsdk_system(sim.api_url) as system:
        fence, params = GeofenceAsync(system), ParamAsync(system)
        await geofence.upload(fence, params, [KEEP_IN, KEEP_OUT], breach_action=3)
        assert await params.get_param_int("GF_ACTION") == 3
        assert sim.truth()["geofence"]["areas"] == 2
        data = await fence.download_geofence()
        [polygon] = data.polygons
        [circle] = data.circles
        assert polygon.fence_type == FenceType.INCLUSION
        assert [(round(p.latitude_deg, 7), round(p.longitude_deg, 7)) for p in polygon.points] == [
            (round(p.lat, 7), round(p.lon, 7)) for p in KEEP_IN.vertices or []
        ]
        assert circle.fence_type == FenceType.EXCLUSION and circle.radius == pytest.approx(10.0)

        await geofence.upload(fence, params, [], breach_action=2)  # no zones: cleared
        assert sim.truth()["geofence"]["areas"] == 0
        assert (await fence.download_geofence()).polygons == []


async def test_a_fence_beyond_px4s_storage_is_refused_and_nothing_changes(sim: SimHandle) -> None:
    huge = FenceZone(
        name="coast",
        inclusion=True,
        vertices=[
            at(300 * math.cos(a / 70 * 2 * math.pi), 300 * math.sin(a / 70 * 2 * math.pi))
            for a in range(70)
        ],
    )
    with pytest.raises(geofence.FenceError, match="at most 64"):
        geofence.fence_data([huge])
    async with mavsdk_system(sim.api_url) as system:
        fence, params = GeofenceAsync(system), ParamAsync(system)
        await geofence.upload(fence, params, [KEEP_OUT], breach_action=2)
        # Sent anyway (as a client without the check would): PX4's MISSION_ACK is NO_SPACE.
        sim.gcs.wait_for("HEARTBEAT")
        sim.gcs.conn.mav.mission_count_send(1, 1, 65, mav.MAV_MISSION_TYPE_FENCE)
        ack = sim.gcs.wait_for(
            "MISSION_ACK", lambda m: m.mission_type == mav.MAV_MISSION_TYPE_FENCE
        )
        assert ack.type == mav.MAV_MISSION_NO_SPACE
        assert sim.truth()["geofence"]["areas"] == 1  # the fence on board is unchanged


async def _take_off_with_the_fence(
    sim: SimHandle, system: Any, gf_action: int
) -> tuple[TelemetryAsync, ActionAsync]:
    tel, action = TelemetryAsync(system), ActionAsync(system)
    fence, params = GeofenceAsync(system), ParamAsync(system)
    await wait_healthy(tel)
    await geofence.upload(fence, params, [KEEP_IN, KEEP_OUT], breach_action=gf_action)
    await action.set_takeoff_altitude(10.0)
    await action.arm()
    await action.takeoff()
    await wait_altitude(tel, 9.0, within_s=30)
    return tel, action


async def _breach(sim: SimHandle) -> dict[str, Any]:
    for _ in range(600):
        if sim.truth()["geofence"]["breaches"]:
            break
        await asyncio.sleep(0.1)
    [breach] = sim.truth()["geofence"]["breaches"]
    return dict(breach)


async def _fly_a_mission_through_the_keep_out_zone(system: Any) -> None:
    """North at 10 m through the keep-out circle (30..50 m north) to 60 m, as a delivery flies."""
    a, b = at(5, 0), at(60, 0)
    cruise = HOME.alt_amsl + 10.0
    mission = MissionRawAsync(system)
    await upload_mission(
        mission,
        [
            item(0, mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL_INT, a.lat, a.lon, cruise),
            item(1, mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL_INT, b.lat, b.lon, cruise),
        ],
    )
    await mission.start_mission()


def _north(sim: SimHandle) -> float:
    return float(sim.truth()["position_ned_m"][0])


async def test_a_mission_into_a_keep_out_zone_with_hold_stops_where_the_breach_was_seen() -> None:
    """PX4 SITL (SIH), the same flight: breach reported at 31.4 m north, braked to 38.4 m, back
    to 30.7 m, held there."""
    with sim_process() as sim:
        async with mavsdk_system(sim.api_url) as system:
            tel, _ = await _take_off_with_the_fence(sim, system, 2)
            await _fly_a_mission_through_the_keep_out_zone(system)
            breach = await _breach(sim)
            assert breach["what"] == "exclusion" and breach["action"] == 2
            n, e = PROJ.project(breach["lat"], breach["lon"])
            assert math.hypot(n - 40, e) <= 10.5, (n, e)  # seen at the circle's edge
            await first(tel.subscribe_flight_mode(), 10, lambda m: m == FlightMode.HOLD)
            texts = [m.text for m in sim.gcs.of_type("STATUSTEXT")]
            assert BREACH in texts and "Failsafe activated" in texts
            await asyncio.sleep(8.0)
            assert sim.truth()["nav_state"] == "AUTO_LOITER"
            assert abs(_north(sim) - n) < 1.5  # back where the breach was seen


async def test_a_return_on_breach_holds_com_fail_act_t_first_then_returns_home() -> None:
    """PX4 SITL (SIH): "Failsafe activated: entering Hold for 5 seconds", Hold at the braking
    point, 5 s later "Failsafe activated" and RTL home."""
    with sim_process() as sim:
        async with mavsdk_system(sim.api_url) as system:
            tel, _ = await _take_off_with_the_fence(sim, system, 3)
            heard: list[str] = []

            async def listen() -> None:  # through MAVSDK, which joins a long text's chunks
                async for t in tel.subscribe_status_text():
                    heard.append(t.text)

            listening = asyncio.create_task(listen())
            await _fly_a_mission_through_the_keep_out_zone(system)
            breach = await _breach(sim)
            assert breach["action"] == 3
            await first(tel.subscribe_flight_mode(), 5, lambda m: m == FlightMode.HOLD)
            texts = [m.text for m in sim.gcs.of_type("STATUSTEXT")]
            assert "Failsafe activated: entering Hold for 5 seconds" in texts
            await first(tel.subscribe_flight_mode(), 15, lambda m: m == FlightMode.RETURN_TO_LAUNCH)
            # Timed on the simulator's clock from the breach, when the Hold began: the mode
            # reaches this test late on a loaded machine, so only the lower bound is tight.
            held_s = sim.truth()["time_s"] - breach["time_s"]
            assert 4.9 <= held_s <= 8.0, held_s
            assert sim.truth()["nav_state"] == "AUTO_RTL"
            assert "Failsafe activated" in [m.text for m in sim.gcs.of_type("STATUSTEXT")]
            await asyncio.sleep(1.0)
            listening.cancel()
            # 51 characters: over STATUSTEXT's 50, sent in two chunks as PX4 does, heard whole.
            assert "RTL: start return at 102 m (30 m above destination)" in heard, heard


async def test_a_go_to_through_a_keep_out_zone_with_hold_flies_on_to_its_point() -> None:
    """PX4's Hold keeps a loiter it is established on, and NAV_LOITER_RAD (80 m) makes any go-to
    point within ~80 m one: PX4 SITL (SIH) breached at 31 m and flew on to the go-to's 60 m."""
    with sim_process() as sim:
        async with mavsdk_system(sim.api_url) as system:
            tel, action = await _take_off_with_the_fence(sim, system, 2)
            target = at(60, 0)
            await action.goto_location(target.lat, target.lon, HOME.alt_amsl + 10.0, math.nan)
            breach = await _breach(sim)
            assert breach["action"] == 2
            for _ in range(300):
                if _north(sim) > 58.0:
                    break
                await asyncio.sleep(0.1)
            assert _north(sim) > 58.0
            assert sim.truth()["nav_state"] == "AUTO_LOITER"
