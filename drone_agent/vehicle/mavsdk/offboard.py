"""The offboard capability: velocity setpoints in NED. PX4 only switches to offboard once it
has a setpoint, so ``start`` sends a zero velocity first."""

from __future__ import annotations

import math

from mavsdk.asyncio import System
from mavsdk.asyncio.plugins.offboard import OffboardAsync
from mavsdk.plugins.offboard import VelocityNedYaw

from ..base import FlightMode, Result
from .calls import Commands
from .telemetry import StateCache


class Offboard:
    def __init__(
        self, system: System, cache: StateCache, commands: Commands, mode_switch_wait_s: float
    ) -> None:
        self._plugin = OffboardAsync(system)
        self._cache = cache
        self._call = commands
        self._mode_wait_s = mode_switch_wait_s

    async def start(self) -> Result:
        yaw_deg = math.degrees(self._cache.state.heading_rad or 0.0)
        first = await self._call(
            "offboard setpoint",
            lambda: self._plugin.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, yaw_deg)),
        )
        if not first.ok:
            return first
        result = await self._call("start offboard", self._plugin.start)
        if result.ok and not await self._cache.wait_mode(
            FlightMode.OFFBOARD, self._mode_wait_s * 2
        ):
            return Result.failure(
                f"autopilot stays in {self._cache.state.flight_mode} after the offboard start"
            )
        return result

    async def set_velocity_ned(
        self, north_m_s: float, east_m_s: float, down_m_s: float, yaw_rad: float
    ) -> Result:
        setpoint = VelocityNedYaw(north_m_s, east_m_s, down_m_s, math.degrees(yaw_rad))
        return await self._call(
            "velocity setpoint", lambda: self._plugin.set_velocity_ned(setpoint)
        )

    async def stop(self) -> Result:
        return await self._call("stop offboard", self._plugin.stop)
