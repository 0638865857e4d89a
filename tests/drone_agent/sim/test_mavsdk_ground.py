"""On the ground through MAVSDK 4: identity, every telemetry stream, parameters, arming rules, gripper."""

from __future__ import annotations

import math
import time

import pytest
from mavsdk.asyncio import Autopilot
from mavsdk.asyncio.plugins.action.action import ActionAsync
from mavsdk.asyncio.plugins.param.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync
from mavsdk.plugins.action import ActionError, ActionResult
from mavsdk.plugins.telemetry import FixType, FlightMode, LandedState
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.autopilot.modes import NavState
from drone_agent.sim.world import World
from tests.drone_agent.sim.conftest import SimHandle, mavsdk_system, sim_process
from tests.drone_agent.sim.flying import first, wait_healthy


async def test_identity_and_every_telemetry_stream(sim: SimHandle) -> None:
    world = World.load()
    async with mavsdk_system(sim.api_url) as system:
        assert await system.autopilot_type() == Autopilot.PX4
        tel = TelemetryAsync(system)
        await wait_healthy(tel)
        pos = await first(tel.subscribe_position())
        assert pos.latitude_deg == pytest.approx(world.origin.lat, abs=2e-5)
        assert pos.longitude_deg == pytest.approx(world.origin.lon, abs=2e-5)
        assert pos.absolute_altitude_m == pytest.approx(world.ground_alt_amsl + 0.3, abs=2.0)
        home = await first(tel.subscribe_home())
        assert home.latitude_deg == pytest.approx(world.origin.lat, abs=2e-5)
        assert await first(tel.subscribe_in_air()) is False
        assert await first(tel.subscribe_landed_state()) == LandedState.ON_GROUND
        assert await first(tel.subscribe_armed()) is False
        assert await first(tel.subscribe_flight_mode()) == FlightMode.HOLD
        q = await first(tel.subscribe_attitude_quaternion())
        assert math.isclose(q.w**2 + q.x**2 + q.y**2 + q.z**2, 1.0, abs_tol=1e-3)
        euler = await first(tel.subscribe_attitude_euler())
        assert abs(euler.roll_deg) < 3 and abs(euler.pitch_deg) < 3
        vel = await first(tel.subscribe_velocity_ned())
        assert abs(vel.north_m_s) < 0.5 and abs(vel.down_m_s) < 0.5
        gps = await first(tel.subscribe_gps_info())
        assert gps.num_satellites == 16 and gps.fix_type == FixType.FIX_3D
        raw = await first(tel.subscribe_raw_gps())
        assert raw.latitude_deg == pytest.approx(world.origin.lat, abs=5e-5)
        battery = await first(tel.subscribe_battery())
        assert battery.voltage_v == pytest.approx(12 * 4.2, abs=1.0)
        assert battery.remaining_percent == pytest.approx(100.0, abs=1.0)
        rng = await first(tel.subscribe_distance_sensor())
        assert 0.0 < rng.current_distance_m < 0.3 and rng.maximum_distance_m == pytest.approx(50.0)
        alt = await first(tel.subscribe_altitude())
        assert alt.altitude_amsl_m == pytest.approx(world.ground_alt_amsl + 0.3, abs=2.0)
        heading = await first(tel.subscribe_heading())
        assert 0.0 <= heading.heading_deg < 360.0
        pv = await first(tel.subscribe_position_velocity_ned())
        assert abs(pv.position.north_m) < 2.0 and abs(pv.position.down_m) < 2.0
    hb = sim.gcs.wait_for("HEARTBEAT", lambda m: m.get_srcComponent() == 1)
    assert (hb.type, hb.autopilot) == (mav.MAV_TYPE_HEXAROTOR, mav.MAV_AUTOPILOT_PX4)
    assert hb.custom_mode == (4 << 16) | (3 << 24)  # AUTO.LOITER: PX4's Hold


async def test_parameters_keep_px4_types_and_bytewise_ints(sim: SimHandle) -> None:
    async with mavsdk_system(sim.api_url) as system:
        param = ParamAsync(system)
        assert await param.get_param_float("MIS_TAKEOFF_ALT") == pytest.approx(2.5)
        assert await param.get_param_int("COM_OBL_RC_ACT") == 0
        assert await param.get_param_int("MAV_TYPE") == mav.MAV_TYPE_HEXAROTOR
        await param.set_param_int("COM_OBL_RC_ACT", 5)
        assert await param.get_param_int("COM_OBL_RC_ACT") == 5
        action = ActionAsync(system)
        await action.set_takeoff_altitude(12.0)
        assert await action.get_takeoff_altitude() == pytest.approx(12.0)
    # On the wire the INT32 travels byte-wise in the float field (PARAM_ENCODE_BYTEWISE).
    sim.gcs.conn.mav.param_request_read_send(1, 1, b"COM_OBL_RC_ACT", -1)
    value = sim.gcs.wait_for("PARAM_VALUE", lambda m: m.param_id == "COM_OBL_RC_ACT")
    assert value.param_type == mav.MAV_PARAM_TYPE_INT32
    assert value.param_value == pytest.approx(
        7.006e-45, rel=1e-2
    )  # the bytes of int32 5 read as float
    version = sim.gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert version.result == mav.MAV_RESULT_ACCEPTED
    av = sim.gcs.wait_for("AUTOPILOT_VERSION")
    assert av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    assert av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    assert not av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST


async def test_arming_refused_at_boot_then_allowed_and_gripper_releases() -> None:
    with sim_process("--param", "PD_GRIPPER_TO=12", health_s=12.0) as sim:
        async with mavsdk_system(sim.api_url) as system:
            action = ActionAsync(system)
            with pytest.raises(ActionError) as refused:
                await action.arm()  # the first seconds after boot: health checks not passed yet
            assert refused.value.result == ActionResult.COMMAND_DENIED
            sim.gcs.wait_for("STATUSTEXT", lambda m: "Arming denied" in m.text)
            await wait_healthy(TelemetryAsync(system), within_s=15.0)
            await action.arm()
            await action.disarm()
            # DO_GRIPPER as PX4's payload deliverer answers it: IN_PROGRESS, then ACCEPTED after
            # PD_GRIPPER_TO. (MAVSDK 4.0's Gripper plugin reports the IN_PROGRESS as UNKNOWN and then
            # crashes on the final ACK -- against PX4 SITL just the same -- so this goes raw.)
            first_answer = sim.gcs.command(mav.MAV_CMD_DO_GRIPPER, 1, mav.GRIPPER_ACTION_RELEASE)
            assert (first_answer.result, first_answer.progress) == (mav.MAV_RESULT_IN_PROGRESS, 255)
            assert sim.truth()["payload_kg"] == 0.0  # the parcel drops as the servo opens
            again = sim.gcs.command(mav.MAV_CMD_DO_GRIPPER, 1, mav.GRIPPER_ACTION_RELEASE)
            assert again.result == mav.MAV_RESULT_TEMPORARILY_REJECTED  # the same action under way
            done = sim.gcs.wait_for(
                "COMMAND_ACK",
                lambda m: (
                    m.command == mav.MAV_CMD_DO_GRIPPER and m.result == mav.MAV_RESULT_ACCEPTED
                ),
            )
            assert done.target_system == 250  # the late answer goes to whoever asked
            assert (
                sim.gcs.command(mav.MAV_CMD_DO_GRIPPER, 1, mav.GRIPPER_ACTION_RELEASE).result
                == mav.MAV_RESULT_ACCEPTED
            )
            assert sim.gcs.command(mav.MAV_CMD_DO_GRIPPER, 1, 7).result == mav.MAV_RESULT_DENIED
            assert len(sim.truth()["releases"]) == 1


async def test_arming_refused_without_gps_fix() -> None:
    with sim_process("--no-gps-fix") as sim:
        async with mavsdk_system(sim.api_url) as system:
            tel = TelemetryAsync(system)
            health = await first(tel.subscribe_health(), 10.0, lambda h: True)
            gps = await first(tel.subscribe_gps_info())
            assert gps.fix_type != FixType.FIX_3D
            assert not health.is_global_position_ok
            action = ActionAsync(system)
            for _ in range(3):  # stays refused, well after the boot checks
                with pytest.raises(ActionError) as refused:
                    await action.arm()
                assert refused.value.result == ActionResult.COMMAND_DENIED
            assert await first(tel.subscribe_armed()) is False
            sim.gcs.wait_for("STATUSTEXT", lambda m: "global position" in m.text)


async def test_offboard_switch_while_disarmed_is_accepted_as_px4_does(sim: SimHandle) -> None:
    ack = sim.gcs.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 6, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    sim.gcs.wait_for(
        "HEARTBEAT",
        lambda m: m.get_srcComponent() == 1 and m.custom_mode == NavState.OFFBOARD.custom_mode,
    )
    arm = sim.gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert arm.result == mav.MAV_RESULT_TEMPORARILY_REJECTED  # nothing to fly on
    assert (
        sim.gcs.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 3).result
        == mav.MAV_RESULT_ACCEPTED
    )


def test_the_api_link_streams_what_px4s_onboard_link_streams() -> None:
    """Besides what MAVSDK reads, PX4 sends the estimator's health, raw IMU and pressure,
    odometry, the controllers' targets, motor outputs, Remote ID, TIMESYNC and PING by default
    on its onboard (API) link: a client meets them on the simulator as on PX4."""
    with sim_process() as sim:
        port = int(sim.api_url.rsplit(":", 1)[1])
        link = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=245)
        try:
            seen: dict[str, object] = {}
            deadline = time.monotonic() + 20.0
            while time.monotonic() < deadline and not PX4_ONBOARD_EXTRAS <= set(seen):
                msg = link.recv_match(blocking=True, timeout=1.0)
                if msg is not None and msg.get_srcSystem() == 1:
                    seen.setdefault(msg.get_type(), msg)
        finally:
            link.close()
    assert PX4_ONBOARD_EXTRAS <= set(seen), PX4_ONBOARD_EXTRAS - set(seen)
    imu = seen["HIGHRES_IMU"]
    assert imu.zacc == pytest.approx(-9.81, abs=0.3)  # type: ignore[attr-defined]  # at rest: gravity
    assert seen["SERVO_OUTPUT_RAW"].servo1_raw == 900  # type: ignore[attr-defined]  # disarmed
    assert 900 < seen["SCALED_PRESSURE"].press_abs < 1013.25  # type: ignore[attr-defined]
    assert seen["TIMESYNC"].tc1 == 0  # type: ignore[attr-defined]  # PX4's own request


PX4_ONBOARD_EXTRAS = {
    "ATTITUDE_TARGET",
    "ESTIMATOR_STATUS",
    "HIGHRES_IMU",
    "ODOMETRY",
    "OPEN_DRONE_ID_LOCATION",
    "OPEN_DRONE_ID_SYSTEM",
    "PING",
    "SCALED_PRESSURE",
    "SERVO_OUTPUT_RAW",
    "TIMESYNC",
    "VIBRATION",
}
