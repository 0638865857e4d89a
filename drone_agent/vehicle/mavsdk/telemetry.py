"""The telemetry capability: MAVSDK's streams folded into one cached ``VehicleState``.

Each stream (position, home, landed state, armed, flight mode, battery, GPS, velocity,
attitude, heading, range finder) runs in its own task and replaces the fields it reports;
``StateCache`` holds the result, which every other capability reads and updates.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from collections.abc import AsyncIterator, Callable
from dataclasses import replace
from typing import Any

import structlog
from mavsdk.asyncio import MavsdkError, System
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.telemetry import FixType

from skydrop_contracts.enums import GpsFix
from skydrop_contracts.geo import GeoPoint

from ..base import FlightMode, VehicleState
from ..range_finder import RangeFinderReadings
from .calls import Stream

log = structlog.get_logger(__name__)

#: Position, velocity and attitude as often as the landing steps (setpoint_rate_hz), so each
#: control step sees a fresh sample.
STREAM_RATE_HZ = 20.0

_FIX = {
    FixType.NO_GPS: GpsFix.NONE,
    FixType.NO_FIX: GpsFix.NONE,
    FixType.FIX_2D: GpsFix.FIX_2D,
    FixType.FIX_3D: GpsFix.FIX_3D,
    FixType.FIX_DGPS: GpsFix.DGPS,
    FixType.RTK_FLOAT: GpsFix.RTK_FLOAT,
    FixType.RTK_FIXED: GpsFix.RTK_FIXED,
}


class StateCache:
    """The latest ``VehicleState``; a flight-mode report wakes whoever waits for a mode."""

    def __init__(self) -> None:
        self.state = VehicleState()
        self.mode_changed = asyncio.Event()

    def update(self, **changes: Any) -> None:
        self.state = replace(self.state, **changes)

    async def wait_mode(self, mode: FlightMode, timeout_s: float) -> bool:
        """True once the autopilot reports ``mode``; False if it does not within ``timeout_s``."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout_s
        while self.state.flight_mode is not mode:
            remaining = deadline - loop.time()
            if remaining <= 0:
                return False
            self.mode_changed.clear()
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(remaining):
                    await self.mode_changed.wait()
        return True


async def follow(
    open_stream: Callable[[], AsyncIterator[Any]], apply: Callable[[Any], None]
) -> None:
    async for value in open_stream():
        try:
            apply(value)
        except (TypeError, ValueError) as exc:  # one bad sample must not end the stream
            log.warning("bad telemetry sample", error=str(exc))


class Telemetry:
    def __init__(self, system: System, cache: StateCache) -> None:
        self.plugin = TelemetryAsync(system)
        self._cache = cache
        self._update = cache.update
        self._ranges = RangeFinderReadings()

    def streams(self) -> list[Stream]:
        t, update = self.plugin, self._update
        return [
            (t.subscribe_position, self._on_position),
            (t.subscribe_home, self._on_home),
            (t.subscribe_in_air, lambda v: update(in_air=bool(v), landed_known=True)),
            (t.subscribe_armed, lambda v: update(armed=bool(v))),
            (t.subscribe_health, lambda h: update(armable=bool(h.is_armable))),
            (t.subscribe_flight_mode, self._on_flight_mode),
            (t.subscribe_battery, self._on_battery),
            (
                t.subscribe_gps_info,
                lambda g: update(
                    gps_fix=_FIX.get(g.fix_type, GpsFix.NONE), gps_satellites=int(g.num_satellites)
                ),
            ),
            (
                # LOCAL_POSITION_NED's float velocity: velocity_ned comes from GLOBAL_POSITION_INT
                # in whole cm/s, truncated, and the landing's odometry integrates it.
                t.subscribe_position_velocity_ned,
                lambda pv: update(
                    vel_ned_m_s=(pv.velocity.north_m_s, pv.velocity.east_m_s, pv.velocity.down_m_s)
                ),
            ),
            (
                t.subscribe_attitude_euler,
                lambda a: update(
                    attitude_rpy_rad=(
                        math.radians(a.roll_deg),
                        math.radians(a.pitch_deg),
                        math.radians(a.yaw_deg),
                    ),
                    time_boot_s=a.timestamp_us / 1e6 if a.timestamp_us else None,
                ),
            ),
            (t.subscribe_heading, lambda h: update(heading_rad=math.radians(h.heading_deg))),
            (t.subscribe_distance_sensor, self._on_distance),
        ]

    async def set_rates(self) -> None:
        t = self.plugin
        for setter in (
            t.set_rate_position,
            t.set_rate_position_velocity_ned,
            t.set_rate_attitude_euler,
            t.set_rate_distance_sensor,
        ):
            with contextlib.suppress(MavsdkError):
                await setter(STREAM_RATE_HZ)

    def _on_position(self, p: Any) -> None:
        if math.isnan(p.latitude_deg) or math.isnan(p.absolute_altitude_m):
            return
        self._update(
            position=GeoPoint(
                lat=p.latitude_deg, lon=p.longitude_deg, alt_amsl=p.absolute_altitude_m
            ),
            alt_rel_m=p.relative_altitude_m,
        )

    def _on_home(self, h: Any) -> None:
        if math.isnan(h.latitude_deg) or math.isnan(h.absolute_altitude_m):
            return
        self._update(
            home=GeoPoint(lat=h.latitude_deg, lon=h.longitude_deg, alt_amsl=h.absolute_altitude_m)
        )

    def _on_flight_mode(self, mode: Any) -> None:
        self._update(flight_mode=FlightMode.__members__.get(mode.name, FlightMode.UNKNOWN))
        self._cache.mode_changed.set()

    def _on_battery(self, b: Any) -> None:
        pct = b.remaining_percent
        self._update(
            battery_v=None if math.isnan(b.voltage_v) else b.voltage_v,
            battery_pct=None if math.isnan(pct) else max(0.0, min(100.0, pct)),
        )

    def _on_distance(self, d: Any) -> None:
        self._update(
            range_m=self._ranges.update(
                d.current_distance_m, d.minimum_distance_m, d.maximum_distance_m
            )
        )
