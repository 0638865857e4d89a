"""Small async helpers for driving the simulator through MAVSDK in tests."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncGenerator, Callable
from typing import Any, TypeVar

from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync
from mavsdk.plugins.mission_raw import MissionItem
from pymavlink.dialects.v20 import common as mav

T = TypeVar("T")
NAN = float("nan")
#: Wall time after an upload until PX4's navigator has it (the simulator's MISSION_LOAD_S,
#: 0.2 s of simulated time, at any speed factor from 1).
MISSION_LOAD_WAIT_S = 0.25


async def first(
    stream: AsyncGenerator[T, None],
    within_s: float = 10.0,
    predicate: Callable[[T], bool] = lambda _: True,
) -> T:
    """The first item of a MAVSDK stream that satisfies ``predicate``."""

    async def _wait() -> T:
        async for item in stream:
            if predicate(item):
                return item
        raise AssertionError("stream ended")

    try:
        async with asyncio.timeout(within_s):
            return await _wait()
    finally:
        await stream.aclose()


async def wait_healthy(tel: TelemetryAsync, within_s: float = 20.0) -> Any:
    return await first(
        tel.subscribe_health(),
        within_s,
        lambda h: h.is_global_position_ok and h.is_home_position_ok and h.is_armable,
    )


async def wait_disarmed(tel: TelemetryAsync, within_s: float) -> None:
    await first(tel.subscribe_armed(), within_s, lambda armed: not armed)


async def wait_altitude(tel: TelemetryAsync, above_m: float, within_s: float) -> Any:
    return await first(
        tel.subscribe_position(), within_s, lambda p: p.relative_altitude_m >= above_m
    )


def item(
    seq: int,
    command: int,
    frame: int,
    lat: float = 0.0,
    lon: float = 0.0,
    alt: float = 0.0,
    p1: float = 0.0,
    p2: float = 0.0,
) -> MissionItem:
    x, y = (
        (int(round(lat * 1e7)), int(round(lon * 1e7))) if frame != mav.MAV_FRAME_MISSION else (0, 0)
    )
    return MissionItem(seq, frame, command, 1 if seq == 0 else 0, 1, p1, p2, 0.0, NAN, x, y, alt, 0)


async def upload_mission(mission: MissionRawAsync, items: list[MissionItem]) -> None:
    """Upload and wait until the navigator has the mission: mission mode is refused before."""
    await mission.upload_mission(items)
    await asyncio.sleep(MISSION_LOAD_WAIT_S)
