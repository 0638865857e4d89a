"""The action capability: arm, disarm, hold, go to, land, return, and setting home."""

from __future__ import annotations

import asyncio
import math

from mavsdk.asyncio import System
from mavsdk.asyncio.plugins.action import ActionAsync

from skydrop_contracts.geo import GeoPoint

from ..base import Result, home_within
from .calls import Commands
from .telemetry import StateCache

#: PX4 streams HOME_POSITION slowly (and on change): how long a new home may take to show.
HOME_CONFIRM_S = 10.0
#: How close the reported home must come to the requested one (PX4 keeps it as float32 metres).
HOME_TOLERANCE_M = 0.5


class Action:
    def __init__(self, system: System, cache: StateCache, commands: Commands) -> None:
        self._plugin = ActionAsync(system)
        self._cache = cache
        self._call = commands

    async def arm(self) -> Result:
        return await self._call("arm", self._plugin.arm)

    async def disarm(self) -> Result:
        return await self._call("disarm", self._plugin.disarm)

    async def hold(self) -> Result:
        return await self._call("hold", self._plugin.hold)

    async def goto(self, point: GeoPoint, yaw_rad: float | None = None) -> Result:
        yaw_deg = math.nan if yaw_rad is None else math.degrees(yaw_rad)
        return await self._call(
            "go to",
            lambda: self._plugin.goto_location(point.lat, point.lon, point.alt_amsl, yaw_deg),
        )

    async def land(self) -> Result:
        return await self._call("land", self._plugin.land)

    async def return_to_launch(self) -> Result:
        return await self._call("return to launch", self._plugin.return_to_launch)

    async def set_home(self, point: GeoPoint) -> Result:
        """Set home, then wait until the autopilot reports it there."""
        sent = await self._call(
            "set home",
            lambda: self._plugin.set_home(False, point.lat, point.lon, point.alt_amsl),
        )
        if not sent.ok:
            return sent
        loop = asyncio.get_running_loop()
        deadline = loop.time() + HOME_CONFIRM_S
        while loop.time() < deadline:
            home = self._cache.state.home
            if home is not None and home_within(home, point, HOME_TOLERANCE_M):
                return Result.success()
            await asyncio.sleep(0.1)
        return Result.failure(
            f"set home: accepted, but the autopilot still reports home at {self._cache.state.home}"
        )
