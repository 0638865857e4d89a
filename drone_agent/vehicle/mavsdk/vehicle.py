"""The vehicle adapter over MAVSDK 4 (the native asyncio binding, no mavsdk_server).

``MavsdkVehicle`` composes one object per capability, as MAVSDK splits its plugins:
``telemetry`` (the streams folded into the cached ``VehicleState``), ``mission``,
``action``, ``offboard``, ``airspace`` (fence, breaches, obstacle scans) and the raw-MAVLink
``gripper``. Each stream runs in a task of its own; commands run MAVSDK's blocking calls (the
binding offloads them to a thread) under a timeout and return a ``Result``.
"""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk, MavsdkError, System
from mavsdk.plugins.mavlink_direct import MavlinkDirect

from skydrop_contracts.geo import GeoPoint
from skydrop_contracts.link import FenceZone

from ..base import MissionItem, Result, Vehicle, VehicleState
from .action import Action
from .airspace import Airspace
from .calls import Commands, Stream
from .gripper import Gripper
from .mission import Mission
from .offboard import Offboard
from .telemetry import StateCache, Telemetry, follow


@dataclass(frozen=True, slots=True)
class _Capabilities:
    """What exists while bound to one autopilot."""

    telemetry: Telemetry
    mission: Mission
    action: Action
    offboard: Offboard
    airspace: Airspace
    gripper: Gripper


class MavsdkVehicle(Vehicle):
    def __init__(
        self,
        url: str,
        *,
        discover_timeout_s: float = 10.0,
        mode_switch_retries: int = 5,
        mode_switch_wait_s: float = 1.0,
        release_timeout_s: float = 10.0,
    ) -> None:
        self._url = url
        self._discover_timeout_s = discover_timeout_s
        self._retries = mode_switch_retries
        self._mode_wait_s = mode_switch_wait_s
        self._release_timeout_s = release_timeout_s
        self._mavsdk: Mavsdk | None = None
        self._cache = StateCache()
        self._commands = Commands(self._connected)
        self._bound: _Capabilities | None = None
        self._tasks: list[asyncio.Task[None]] = []

    def state(self) -> VehicleState:
        return self._cache.state

    def _connected(self) -> bool:
        return self._mavsdk is not None and self._cache.state.connected

    # ----------------------------------------------------------------- connection

    async def connect(self) -> Result:
        if self._mavsdk is None:
            self._mavsdk = Mavsdk(
                Configuration.create_with_component_type(ComponentType.COMPANION_COMPUTER)
            )
            try:
                await self._mavsdk.add_any_connection(self._url)
            except MavsdkError as exc:
                self._mavsdk.destroy()
                self._mavsdk = None
                return Result.failure(f"cannot open {self._url}: {exc}")
        system = await self._mavsdk.first_autopilot(self._discover_timeout_s)
        if system is None:
            return Result.failure(
                f"no autopilot on {self._url} within {self._discover_timeout_s:.0f} s"
            )
        self._bind(system)
        return Result.success()

    def _bind(self, system: System) -> None:
        direct = MavlinkDirect(system._system)
        cache, commands = self._cache, self._commands
        gripper = Gripper(
            direct, system._system.get_system_id(), self._connected, self._release_timeout_s
        )
        mission = Mission(
            system,
            direct,
            cache,
            commands,
            mode_switch_retries=self._retries,
            mode_switch_wait_s=self._mode_wait_s,
        )
        cache.update(connected=True)
        telemetry = Telemetry(system, cache)
        caps = _Capabilities(
            telemetry=telemetry,
            mission=mission,
            action=Action(system, cache, commands),
            offboard=Offboard(system, cache, commands, self._mode_wait_s),
            airspace=Airspace(system, telemetry.plugin, direct, cache.update),
            gripper=gripper,
        )
        self._bound = caps
        streams: list[Stream] = [
            (system.is_connected_state, lambda c: cache.update(connected=bool(c))),
            *telemetry.streams(),
            *mission.streams(),
            *caps.airspace.streams(),
        ]
        self._tasks = [asyncio.create_task(follow(*stream)) for stream in streams]
        self._tasks.append(asyncio.create_task(telemetry.set_rates()))
        self._tasks.append(asyncio.create_task(mission.learn()))

    async def close(self) -> None:
        for task in self._tasks:
            task.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)
        self._tasks = []
        if self._bound is not None:
            self._bound.gripper.close()
            self._bound.mission.close()
            self._bound.airspace.close()
        if self._mavsdk is not None:
            self._mavsdk.destroy()
            self._mavsdk = None
        self._cache.update(connected=False)

    async def _run(self, what: str, act: Callable[[_Capabilities], Awaitable[Result]]) -> Result:
        """``act`` on the bound capabilities; before the first connection, ``what`` fails."""
        if self._bound is None:
            return Result.failure(f"{what}: autopilot not connected")
        return await act(self._bound)

    # ----------------------------------------------------------------- commands

    async def upload_mission(self, items: Sequence[MissionItem]) -> Result:
        return await self._run("upload mission", lambda c: c.mission.upload(items))

    async def upload_fence(self, zones: Sequence[FenceZone], breach_action: int) -> Result:
        if not self._cache.state.connected:  # Airspace calls MAVSDK directly, not through Commands
            return Result.failure("upload fence: autopilot not connected")
        return await self._run(
            "upload fence", lambda c: c.airspace.upload_fence(zones, breach_action)
        )

    async def start_mission(self) -> Result:
        return await self._run("start mission", lambda c: c.mission.start())

    async def arm(self) -> Result:
        return await self._run("arm", lambda c: c.action.arm())

    async def disarm(self) -> Result:
        return await self._run("disarm", lambda c: c.action.disarm())

    async def hold(self) -> Result:
        return await self._run("hold", lambda c: c.action.hold())

    async def goto(self, point: GeoPoint, yaw_rad: float | None = None) -> Result:
        return await self._run("go to", lambda c: c.action.goto(point, yaw_rad))

    async def land(self) -> Result:
        return await self._run("land", lambda c: c.action.land())

    async def return_to_launch(self) -> Result:
        return await self._run("return to launch", lambda c: c.action.return_to_launch())

    async def set_home(self, point: GeoPoint) -> Result:
        return await self._run("set home", lambda c: c.action.set_home(point))

    async def start_offboard(self) -> Result:
        return await self._run("offboard setpoint", lambda c: c.offboard.start())

    async def set_velocity_ned(
        self, north_m_s: float, east_m_s: float, down_m_s: float, yaw_rad: float
    ) -> Result:
        return await self._run(
            "velocity setpoint",
            lambda c: c.offboard.set_velocity_ned(north_m_s, east_m_s, down_m_s, yaw_rad),
        )

    async def stop_offboard(self) -> Result:
        return await self._run("stop offboard", lambda c: c.offboard.stop())

    async def release_payload(self, instance: int) -> Result:
        return await self._run("gripper release", lambda c: c.gripper.release(instance))
