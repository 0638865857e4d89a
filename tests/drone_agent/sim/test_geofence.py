"""PX4's geofence in the simulator, through MAVSDK's geofence plugin as the agent uploads it:
the fence mission type (upload, download, clear, PX4's limits) and a breach with its action."""

from __future__ import annotations

import asyncio
import math

import pytest
from mavsdk.asyncio.plugins.action.action import ActionAsync
from mavsdk.asyncio.plugins.geofence import FenceType, GeofenceAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync
from mavsdk.plugins.telemetry import FlightMode
from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.world import World
from drone_agent.vehicle.mavsdk import geofence
from skydrop_contracts.geo import LocalProjection
from skydrop_contracts.link import FencePoint, FenceZone
from tests.drone_agent.sim.conftest import SimHandle, mavsdk_system, sim_process
from tests.drone_agent.sim.flying import first, wait_altitude, wait_healthy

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


@pytest.mark.parametrize(
    ("gf_action", "mode", "nav_state"),
    [
        (2, FlightMode.HOLD, "AUTO_LOITER"),
        (3, FlightMode.RETURN_TO_LAUNCH, "AUTO_RTL"),
    ],
)
async def test_flying_into_a_keep_out_zone_breaches_and_px4s_action_follows(
    gf_action: int, mode: FlightMode, nav_state: str
) -> None:
    with sim_process() as sim:
        async with mavsdk_system(sim.api_url) as system:
            tel, action = TelemetryAsync(system), ActionAsync(system)
            fence, params = GeofenceAsync(system), ParamAsync(system)
            await wait_healthy(tel)
            await geofence.upload(fence, params, [KEEP_IN, KEEP_OUT], breach_action=gf_action)
            await action.set_takeoff_altitude(10.0)
            await action.arm()
            await action.takeoff()
            await wait_altitude(tel, 9.0, within_s=30)
            target = at(60, 0)  # straight through the keep-out circle at 30..50 m north
            await action.goto_location(target.lat, target.lon, HOME.alt_amsl + 10.0, math.nan)
            for _ in range(600):  # not the flight mode: after the take-off it is in Hold already
                if sim.truth()["geofence"]["breaches"]:
                    break
                await asyncio.sleep(0.1)
            await first(tel.subscribe_flight_mode(), 10, lambda m: m == mode)
            truth = sim.truth()
            [breach] = truth["geofence"]["breaches"]
            assert breach["what"] == "exclusion" and breach["action"] == gf_action
            n, e = PROJ.project(breach["lat"], breach["lon"])
            assert math.hypot(n - 40, e) <= 10.5, (n, e)  # seen at the circle's edge
            assert truth["nav_state"] == nav_state
            texts = [m.text for m in sim.gcs.of_type("STATUSTEXT")]
            assert "Geofence: approaching or outside geofence" in texts
            assert "Failsafe activated" in texts
            if gf_action == 2:  # Hold stays where the breach was seen, inside the zone's edge
                await asyncio.sleep(3.0)
                n, e, _ = sim.truth()["position_ned_m"]
                assert math.hypot(n - 40, e) > 8.0, (n, e)
