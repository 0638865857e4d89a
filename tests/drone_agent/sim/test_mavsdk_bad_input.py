"""Bad MAVLink gets PX4's answers (as checked on PX4 SITL 1.15) and never takes the simulator down."""

from __future__ import annotations

import asyncio
import math
import random
import socket
import struct
import time
from functools import partial
from typing import Any

import pytest
from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
from mavsdk.asyncio.plugins.param.param import ParamAsync
from mavsdk.plugins.mission_raw import MissionRawError, MissionRawResult
from pymavlink.dialects.v20 import common as mav

from tests.drone_agent.sim.conftest import SimHandle, mavsdk_system
from tests.drone_agent.sim.flying import item


def test_commands_and_requests_get_px4s_results(sim: SimHandle) -> None:
    gcs = sim.gcs
    assert gcs.command(31999).result == mav.MAV_RESULT_UNSUPPORTED
    assert gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, 60000).result == mav.MAV_RESULT_DENIED
    assert (
        gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_HEARTBEAT, 100000).result
        == mav.MAV_RESULT_FAILED
    )
    assert (
        gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_VFR_HUD, 1_000_000).result
        == mav.MAV_RESULT_ACCEPTED
    )
    since = time.monotonic()
    assert (
        gcs.command(mav.MAV_CMD_GET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_VFR_HUD).result
        == mav.MAV_RESULT_ACCEPTED
    )
    interval = gcs.wait_for("MESSAGE_INTERVAL", since=since)
    assert (interval.message_id, interval.interval_us) == (mav.MAVLINK_MSG_ID_VFR_HUD, 1_000_000)
    assert gcs.command(mav.MAV_CMD_MISSION_START, 0).result == mav.MAV_RESULT_DENIED  # no mission
    assert (
        gcs.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 7).result
        == mav.MAV_RESULT_TEMPORARILY_REJECTED
    )
    assert (
        gcs.command(mav.MAV_CMD_DO_REPOSITION, -1, 0, 0, math.nan, 0, 0, 0).result
        == mav.MAV_RESULT_UNSUPPORTED
    )
    since = time.monotonic()
    gcs.conn.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 3, 0, 0, 0, 0, 0, 0)
    gcs.wait_for("STATUSTEXT", lambda m: "Unsupported ARM_DISARM" in m.text, since=since)
    time.sleep(0.5)
    assert not [
        m
        for m in gcs.of_type("COMMAND_ACK", since)
        if m.command == mav.MAV_CMD_COMPONENT_ARM_DISARM
    ]  # PX4: silence


def _requests(seq: int, m: Any) -> bool:
    return bool(m.seq == seq)


def _raw_upload(sim: SimHandle, items: list[tuple[int, int]]) -> int:
    """Upload (frame, command) items over the GCS link; the MISSION_ACK type PX4 ends with."""
    gcs = sim.gcs
    since = time.monotonic()
    gcs.conn.mav.mission_count_send(1, 1, len(items), mav.MAV_MISSION_TYPE_MISSION)
    for seq, (frame, command) in enumerate(items):
        gcs.wait_for("MISSION_REQUEST_INT", partial(_requests, seq), timeout=15, since=since)
        gcs.conn.mav.mission_item_int_send(
            1, 1, seq, frame, command, 0, 1, 0, 0, 0, 0, 363831000, 1273663000, 90.0, 0
        )
        ack = [m for m in gcs.of_type("MISSION_ACK", since)]
        if ack:
            return int(ack[-1].type)
    return int(gcs.wait_for("MISSION_ACK", timeout=15, since=since).type)


async def test_malformed_missions_are_refused_at_the_item_and_change_nothing(
    sim: SimHandle,
) -> None:
    lat, lon, alt = 36.3831, 127.3663, 90.0
    good = [
        item(0, mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_FRAME_GLOBAL_INT, lat, lon, alt),
        item(1, mav.MAV_CMD_NAV_LAND, mav.MAV_FRAME_GLOBAL_INT, lat, lon, 72.0),
    ]
    unknown_item = [
        good[0],
        item(1, 31999, mav.MAV_FRAME_GLOBAL_INT, lat, lon, alt),
        item(2, mav.MAV_CMD_NAV_LAND, mav.MAV_FRAME_GLOBAL_INT, lat, lon, 72.0),
    ]
    async with mavsdk_system(sim.api_url) as system:
        mission = MissionRawAsync(system)
        await mission.upload_mission(good)
        with pytest.raises(MissionRawError) as refused:
            await mission.upload_mission(unknown_item)
        assert refused.value.result == MissionRawResult.UNSUPPORTED
        g, w = mav.MAV_FRAME_GLOBAL_INT, mav.MAV_CMD_NAV_WAYPOINT
        assert (
            _raw_upload(sim, [(g, w), (mav.MAV_FRAME_LOCAL_NED, w)])
            == mav.MAV_MISSION_UNSUPPORTED_FRAME
        )
        assert (
            _raw_upload(sim, [(g, w), (g, mav.MAV_CMD_DO_CHANGE_SPEED)])
            == mav.MAV_MISSION_UNSUPPORTED
        )
        assert _raw_upload(sim, [(g, w), (mav.MAV_FRAME_MISSION, w)]) == mav.MAV_MISSION_UNSUPPORTED
        kept = await mission.download_mission()
        assert [(i.command, i.z) for i in kept] == [(i.command, pytest.approx(i.z)) for i in good]
        await mission.clear_mission()
        assert await mission.download_mission() == []
    texts = [m.text for m in sim.gcs.of_type("STATUSTEXT")]
    assert "IGN MISSION_ITEM: Invalid item" in texts


async def test_parameter_sets_follow_px4(sim: SimHandle) -> None:
    async with mavsdk_system(sim.api_url) as system:
        param = ParamAsync(system)
        # Beyond the documented @max: PX4's param_set stores it (seen on SITL), so does the simulator.
        await param.set_param_float("MPC_XY_VEL_MAX", 15.0)
        assert await param.get_param_float("MPC_XY_VEL_MAX") == pytest.approx(15.0)
        await param.set_param_float("MPC_XY_VEL_MAX", 12.0)
        # A value breaking a module's invariant is constrained back, with a critical STATUSTEXT.
        await param.set_param_float("MPC_XY_CRUISE", 20.0)
    since = time.monotonic()
    sim.gcs.conn.mav.param_request_read_send(1, 1, b"MPC_XY_CRUISE", -1)
    assert sim.gcs.wait_for(
        "PARAM_VALUE", lambda m: m.param_id == "MPC_XY_CRUISE", since=since
    ).param_value == pytest.approx(12.0)
    sim.gcs.wait_for("STATUSTEXT", lambda m: "Cruise speed has been constrained" in m.text)
    # Wrong type or unknown name: PX4 does not answer at all.
    since = time.monotonic()
    sim.gcs.conn.mav.param_set_send(1, 1, b"MPC_XY_CRUISE", 3.0, mav.MAV_PARAM_TYPE_INT32)
    sim.gcs.conn.mav.param_set_send(1, 1, b"NO_SUCH_PARAM", 1.0, mav.MAV_PARAM_TYPE_REAL32)
    await asyncio.sleep(1.0)
    assert not sim.gcs.of_type("PARAM_VALUE", since)


def test_garbage_never_takes_the_simulator_down(sim: SimHandle) -> None:
    rng = random.Random(7)
    frames = [bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 300))) for _ in range(200)]
    ok = mav.MAVLink_command_long_message(
        1, 1, mav.MAV_CMD_DO_REPOSITION, 0, math.nan, 1, 0, math.inf, math.nan, -math.inf, 1e30
    )
    packed = ok.pack(mav.MAVLink(None, 250, 190))
    frames += [packed[:7], packed[:-2] + b"\x00\x00", b"\xfd" * 64, b"\xfe\x09" + b"\x00" * 10]
    frames += [
        mav.MAVLink_command_long_message(1, 1, c, 0, *(math.nan,) * 7).pack(
            mav.MAVLink(None, 250, 190)
        )
        for c in (176, 400, 22, 21, 20, 192, 300, 211, 224, 179, 512, 511)
    ]
    frames += [mav.MAVLink_mission_count_message(1, 1, 65535, 0).pack(mav.MAVLink(None, 250, 190))]
    frames += [
        mav.MAVLink_param_set_message(1, 1, b"\xff\xfe", 1.0, 99).pack(mav.MAVLink(None, 250, 190))
    ]
    frames += [
        struct.pack("<BBBBBBBHB", 0xFD, 1, 0, 0, 0, 250, 190, 42000 & 0xFFFF, 0) + b"\x00\x00\x00"
    ]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for f in frames:
            s.sendto(f, ("127.0.0.1", sim.api_local_port))
    time.sleep(0.5)
    assert sim.proc.poll() is None
    since = time.monotonic()
    sim.gcs.conn.mav.param_request_read_send(1, 1, b"MIS_TAKEOFF_ALT", -1)
    assert sim.gcs.wait_for("PARAM_VALUE", lambda m: m.param_id == "MIS_TAKEOFF_ALT", since=since)
    assert sim.gcs.wait_for("HEARTBEAT", since=time.monotonic())
