"""Flying through MAVSDK 4 as the agent will: takeoff/land, a delivery mission in AMSL, hold, RTL, offboard."""

from __future__ import annotations

import asyncio
import math

import pytest
from mavsdk.asyncio.plugins.action.action import ActionAsync
from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
from mavsdk.asyncio.plugins.offboard.offboard import OffboardAsync
from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync
from mavsdk.plugins.mission_raw import MissionRawError, MissionRawResult
from mavsdk.plugins.offboard import OffboardError, OffboardResult, VelocityNedYaw
from mavsdk.plugins.telemetry import FlightMode, LandedState
from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.autopilot.modes import NavState
from drone_agent.sim.world import World
from tests.drone_agent.sim.conftest import SimHandle, mavsdk_system, sim_process
from tests.drone_agent.sim.flying import (
    first,
    item,
    upload_mission,
    wait_altitude,
    wait_disarmed,
    wait_healthy,
)

NAN = float("nan")


async def _collect_landed_states(
    tel: TelemetryAsync, out: list[LandedState], started: asyncio.Event
) -> None:
    async for state in tel.subscribe_landed_state():
        started.set()
        if not out or out[-1] != state:
            out.append(state)


async def test_takeoff_and_land_go_through_px4s_landed_states(sim: SimHandle) -> None:
    async with mavsdk_system(sim.api_url) as system:
        tel, action = TelemetryAsync(system), ActionAsync(system)
        await wait_healthy(tel)
        states: list[LandedState] = []
        started = asyncio.Event()
        watcher = asyncio.create_task(_collect_landed_states(tel, states, started))
        async with asyncio.timeout(5.0):  # the stream's first sample before anything moves
            await started.wait()
        await action.set_takeoff_altitude(8.0)
        await action.arm()
        await action.takeoff()
        await wait_altitude(tel, 7.5, within_s=30)
        await first(
            tel.subscribe_flight_mode(), 10, lambda m: m == FlightMode.HOLD
        )  # after takeoff: Hold
        await asyncio.sleep(1.0)  # hover a moment
        await action.land()
        await wait_disarmed(tel, within_s=40)  # COM_DISARM_LAND after touchdown
        await asyncio.sleep(0.5)
        watcher.cancel()
        assert states == [
            LandedState.ON_GROUND,
            LandedState.TAKING_OFF,
            LandedState.IN_AIR,
            LandedState.LANDING,
            LandedState.ON_GROUND,
        ]
    texts = [m.text for m in sim.gcs.of_type("STATUSTEXT")]
    assert texts.index("Landing detected") < texts.index("Disarmed by landing")


async def test_delivery_mission_in_amsl_with_hold_resume_and_release(sim: SimHandle) -> None:
    world = World.load()
    dest = world.marker_geo("destination")
    home = world.origin
    mid_lat, mid_lon = (home.lat + dest.lat) / 2, (home.lon + dest.lon) / 2
    cruise_amsl = dest.alt_amsl + 10.0  # AMSL throughout: the roof is 12 m above the pad
    plan = [
        item(0, mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_FRAME_GLOBAL_INT, home.lat, home.lon, cruise_amsl),
        item(1, mav.MAV_CMD_DO_CHANGE_SPEED, mav.MAV_FRAME_MISSION, p1=1, p2=8.0),
        item(2, mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL_INT, mid_lat, mid_lon, cruise_amsl),
        item(
            3,
            mav.MAV_CMD_NAV_WAYPOINT,
            mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            dest.lat,
            dest.lon,
            cruise_amsl - home.alt_amsl,
        ),
        item(4, mav.MAV_CMD_DO_GRIPPER, mav.MAV_FRAME_MISSION, p1=1, p2=mav.GRIPPER_ACTION_GRAB),
        item(5, mav.MAV_CMD_NAV_LAND, mav.MAV_FRAME_GLOBAL_INT, dest.lat, dest.lon, dest.alt_amsl),
    ]
    async with mavsdk_system(sim.api_url) as system:
        tel, action, mission = TelemetryAsync(system), ActionAsync(system), MissionRawAsync(system)
        await wait_healthy(tel)
        await upload_mission(mission, plan)
        back = await mission.download_mission()
        assert [(i.command, i.x, i.y) for i in back] == [(i.command, i.x, i.y) for i in plan]
        assert (
            back[0].frame == mav.MAV_FRAME_GLOBAL_INT
            and back[3].frame == mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        )
        assert back[0].z == pytest.approx(cruise_amsl) and back[1].param2 == pytest.approx(8.0)
        await action.arm()
        await mission.start_mission()
        await first(mission.subscribe_mission_progress(), 60, lambda p: p.current >= 3)
        await action.hold()  # the operator's emergency stop
        await first(tel.subscribe_flight_mode(), 10, lambda m: m == FlightMode.HOLD)
        await first(
            tel.subscribe_velocity_ned(), 30, lambda v: math.hypot(v.north_m_s, v.east_m_s) < 0.2
        )
        await asyncio.sleep(1.0)  # braked to PX4's stop point; now it must stay there
        held = await first(tel.subscribe_position())
        await asyncio.sleep(2.0)
        still = await first(tel.subscribe_position())
        assert (
            math.hypot(
                still.latitude_deg - held.latitude_deg, still.longitude_deg - held.longitude_deg
            )
            * 111_000
            < 3.0
        )
        assert sim.gcs.of_type("MISSION_CURRENT")[-1].seq == 3  # paused, not skipped
        await mission.start_mission()  # resume
        await first(mission.subscribe_mission_progress(), 60, lambda p: p.current == 5)
        await wait_disarmed(tel, within_s=60)
    reached = [m.seq for m in sim.gcs.of_type("MISSION_ITEM_REACHED")]
    in_order = [s for i, s in enumerate(reached) if i == 0 or s != reached[i - 1]]
    assert in_order == [0, 1, 2, 3, 4, 5]
    assert len(reached) > len(in_order)  # repeated, as PX4 does
    truth = sim.truth()
    touchdown = truth["touchdowns"][-1]
    dest_m = world.marker("destination")
    assert (
        math.hypot(touchdown["north_m"] - dest_m.north_m, touchdown["east_m"] - dest_m.east_m) < 3.0
    )
    assert -touchdown["down_m"] == pytest.approx(
        dest_m.alt_amsl - world.ground_alt_amsl + 0.3, abs=0.05
    )  # on the roof
    assert truth["payload_kg"] == pytest.approx(5.0)  # the in-mission GRAB kept it closed
    # Landed on the roof: the agent drops the parcel through the floor of the box.
    release = sim.gcs.command(mav.MAV_CMD_DO_GRIPPER, 1, mav.GRIPPER_ACTION_RELEASE)
    assert release.result == mav.MAV_RESULT_IN_PROGRESS
    dropped = sim.truth()
    assert dropped["payload_kg"] == 0.0
    assert -dropped["releases"][-1]["down_m"] == pytest.approx(-touchdown["down_m"], abs=0.05)


async def test_rtl_climbs_returns_and_lands() -> None:
    with sim_process("--param", "RTL_RETURN_ALT=20") as sim:
        async with mavsdk_system(sim.api_url) as system:
            tel, action = TelemetryAsync(system), ActionAsync(system)
            await wait_healthy(tel)
            home = await first(tel.subscribe_home())
            await action.set_takeoff_altitude(6.0)
            await action.arm()
            await action.takeoff()
            await wait_altitude(tel, 5.5, within_s=30)
            await action.goto_location(
                home.latitude_deg + 0.0004, home.longitude_deg, home.absolute_altitude_m + 8.0, NAN
            )
            await first(
                tel.subscribe_position(),
                40,
                lambda p: (p.latitude_deg - home.latitude_deg) * 111_000 > 40,
            )
            await action.return_to_launch()
            climbed = await first(
                tel.subscribe_position(), 30, lambda p: p.relative_altitude_m > 19.0
            )
            assert (
                climbed.latitude_deg - home.latitude_deg
            ) * 111_000 > 35  # climbs before it returns
            await first(tel.subscribe_landed_state(), 60, lambda s: s == LandedState.LANDING)
            over_home = await first(tel.subscribe_position())
            assert (
                math.hypot(
                    over_home.latitude_deg - home.latitude_deg,
                    over_home.longitude_deg - home.longitude_deg,
                )
                * 111_000
                < 3
            )
            await wait_disarmed(tel, within_s=60)
        assert any("RTL: start return" in m.text for m in sim.gcs.of_type("STATUSTEXT"))


async def test_offboard_needs_a_stream_and_fails_safe_when_it_stops() -> None:
    with sim_process() as sim:
        async with mavsdk_system(sim.api_url) as system:
            tel, action, offboard = (
                TelemetryAsync(system),
                ActionAsync(system),
                OffboardAsync(system),
            )
            await wait_healthy(tel)
            await action.set_takeoff_altitude(6.0)
            await action.arm()
            await action.takeoff()
            await wait_altitude(tel, 5.5, within_s=30)
            with pytest.raises(OffboardError) as no_setpoint:
                await offboard.start()
            assert no_setpoint.value.result == OffboardResult.NO_SETPOINT_SET
            raw = sim.gcs.command(
                mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 6, 0
            )
            assert raw.result == mav.MAV_RESULT_TEMPORARILY_REJECTED  # airborne, no stream: refused
            assert await first(tel.subscribe_flight_mode()) == FlightMode.HOLD
            await offboard.set_velocity_ned(VelocityNedYaw(2.0, 0.0, 0.0, 0.0))
            await offboard.start()
            await first(tel.subscribe_flight_mode(), 10, lambda m: m == FlightMode.OFFBOARD)
            moving = await first(tel.subscribe_velocity_ned(), 20, lambda v: v.north_m_s > 1.9)
            assert abs(moving.east_m_s) < 0.3
        # The MAVSDK instance is gone: the agent died and its setpoint stream with it.
        posctl = NavState.POSCTL.custom_mode
        sim.gcs.wait_for(
            "HEARTBEAT", lambda m: m.get_srcComponent() == 1 and m.custom_mode == posctl, timeout=15
        )
        assert any("no offboard" in m.text for m in sim.gcs.of_type("STATUSTEXT"))


def _metres(a: object, b: object) -> float:
    """Horizontal distance of two MAVSDK positions (home or position), metres."""
    return (
        math.hypot(
            a.latitude_deg - b.latitude_deg,  # type: ignore[attr-defined]
            (a.longitude_deg - b.longitude_deg) * math.cos(math.radians(b.latitude_deg)),  # type: ignore[attr-defined]
        )
        * 111_320
    )


async def test_home_follows_px4s_rules_and_a_home_set_by_command_stays() -> None:
    """PX4 moves home to where a disarmed vehicle stands and to where it arms; a home set by
    MAV_CMD_DO_SET_HOME with coordinates stays through later arming, and RTL goes there."""
    with sim_process() as sim:
        async with mavsdk_system(sim.api_url) as system:
            tel, action = TelemetryAsync(system), ActionAsync(system)
            await wait_healthy(tel)
            base = await first(tel.subscribe_home())
            await action.set_takeoff_altitude(6.0)
            await action.arm()
            await action.takeoff()
            await wait_altitude(tel, 5.5, within_s=30)
            await action.goto_location(
                base.latitude_deg + 0.0004, base.longitude_deg, base.absolute_altitude_m + 6.0, NAN
            )
            await first(tel.subscribe_position(), 40, lambda p: _metres(p, base) > 43)
            await action.land()
            await wait_disarmed(tel, within_s=60)
            away = await first(tel.subscribe_home(), 10, lambda h: _metres(h, base) > 40)
            assert _metres(away, await first(tel.subscribe_position())) < 1.5  # home came along

            await action.set_home(
                False, base.latitude_deg, base.longitude_deg, base.absolute_altitude_m
            )
            await first(tel.subscribe_home(), 10, lambda h: _metres(h, base) < 0.1)
            await action.arm()
            await action.takeoff()
            await wait_altitude(tel, 5.5, within_s=30)
            home = await first(tel.subscribe_home())
            assert _metres(home, base) < 0.1  # arming did not move a home set by command
            await action.return_to_launch()
            await wait_disarmed(tel, within_s=90)
            assert _metres(await first(tel.subscribe_position()), base) < 3.0


async def test_a_mission_flown_to_its_end_in_the_air_leaves_for_loiter() -> None:
    """PX4's commander: AUTO.MISSION finished in the air -> AUTO.LOITER, holding at the end."""
    with sim_process() as sim:
        async with mavsdk_system(sim.api_url) as system:
            tel, action, mission = (
                TelemetryAsync(system),
                ActionAsync(system),
                MissionRawAsync(system),
            )
            await wait_healthy(tel)
            home = await first(tel.subscribe_home())
            alt = home.absolute_altitude_m + 8.0
            lat = home.latitude_deg + 0.0002
            await upload_mission(
                mission,
                [
                    item(
                        0,
                        mav.MAV_CMD_NAV_TAKEOFF,
                        mav.MAV_FRAME_GLOBAL_INT,
                        home.latitude_deg,
                        home.longitude_deg,
                        alt,
                    ),
                    item(
                        1,
                        mav.MAV_CMD_NAV_WAYPOINT,
                        mav.MAV_FRAME_GLOBAL_INT,
                        lat,
                        home.longitude_deg,
                        alt,
                    ),
                ],  # fmt: skip
            )
            await action.arm()
            await mission.start_mission()
            await first(tel.subscribe_flight_mode(), 10, lambda m: m == FlightMode.MISSION)
            await first(tel.subscribe_flight_mode(), 60, lambda m: m == FlightMode.HOLD)
        loiter = NavState.AUTO_LOITER.custom_mode
        beat = sim.gcs.wait_for(
            "HEARTBEAT", lambda m: m.get_srcComponent() == 1 and m.custom_mode == loiter, timeout=5
        )
        assert beat is not None
        assert any("Mission finished, loitering" in m.text for m in sim.gcs.of_type("STATUSTEXT"))
        t = sim.truth()
        assert not t["on_ground"]


async def test_mission_mode_is_refused_until_the_navigator_has_taken_a_new_upload_in(
    sim: SimHandle,
) -> None:
    """PX4's navigator reads an upload back from dataman and checks it after the ACK: mission
    mode is refused for 0.1-0.2 s (seen on SITL SIH: five starts right after arming all
    refused), so a client must wait before it tries again, as the agent does."""
    async with mavsdk_system(sim.api_url) as system:
        tel, action, mission = TelemetryAsync(system), ActionAsync(system), MissionRawAsync(system)
        await wait_healthy(tel)
        # 5 m above wherever the module's vehicle stands (an earlier test may have landed it on
        # the roof, above the world's origin: a take-off to origin + 5 m is over at once).
        here = await first(tel.subscribe_position())
        plan = [
            item(
                0,
                mav.MAV_CMD_NAV_TAKEOFF,
                mav.MAV_FRAME_GLOBAL_INT,
                here.latitude_deg,
                here.longitude_deg,
                here.absolute_altitude_m + 5,
            )
        ]
        await mission.upload_mission(plan)
        await action.arm()
        with pytest.raises(MissionRawError) as refused:
            await mission.start_mission()
        assert refused.value.result == MissionRawResult.DENIED
        assert await first(tel.subscribe_flight_mode()) != FlightMode.MISSION
        await asyncio.sleep(0.3)  # > 0.2 s of simulated time
        await mission.start_mission()
        await first(tel.subscribe_flight_mode(), 10, lambda m: m == FlightMode.MISSION)
        await action.land()
        await wait_disarmed(tel, within_s=60)
