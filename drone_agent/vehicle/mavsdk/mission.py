"""The mission capability: upload, start, and progress, through MAVSDK's ``mission_raw``.

Missions go in ``MAV_FRAME_GLOBAL_INT`` so altitudes stay AMSL (MAVSDK's ``mission`` plugin
only knows altitudes relative to home). Right after the first mission upload since boot PX4
can refuse the switch to mission mode although ``start_mission`` reports success, so the mode
is checked and the start retried.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import math
from collections.abc import Sequence
from typing import Any

import structlog
from mavsdk.asyncio import MavsdkError, System
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
from mavsdk.plugins.mavlink_direct import MavlinkDirect
from mavsdk.plugins.mission_raw import MissionItem as RawItem

from ..base import FlightMode, MissionItem, NavCommand, Result
from .calls import Commands, Stream
from .telemetry import StateCache

log = structlog.get_logger(__name__)

MAV_FRAME_GLOBAL_INT = 5
UPLOAD_TIMEOUT_S = 30.0
UPLOAD_ATTEMPTS = 3
#: PX4's mission protocol drops a stalled transfer after this long (MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT).
PX4_MISSION_TIMEOUT_S = 5.0
#: The first wait after PX4 refused mission mode, doubling with each refusal (at most 2 s).
REFUSED_START_WAIT_S = 0.25


def to_raw_items(items: Sequence[MissionItem]) -> list[RawItem]:
    """Our AMSL mission items as MAVLink MISSION_ITEM_INT (degE7, metres AMSL)."""
    return [
        RawItem(
            seq=i,
            frame=MAV_FRAME_GLOBAL_INT,
            command=int(item.command),
            current=1 if i == 0 else 0,
            autocontinue=1,
            param1=0.0,  # hold time (waypoint) / pitch (take-off)
            param2=item.acceptance_radius_m if item.command == NavCommand.WAYPOINT else 0.0,
            param3=0.0,
            param4=math.nan,  # yaw: keep the autopilot's choice
            x=round(item.point.lat * 1e7),
            y=round(item.point.lon * 1e7),
            z=float(item.point.alt_amsl),
            mission_type=0,
        )
        for i, item in enumerate(items)
    ]


class Mission:
    """Progress is ``mission_current``/``mission_total`` of the cached state, ``current ==
    total`` once the last item is reached."""

    def __init__(
        self,
        system: System,
        direct: MavlinkDirect,
        cache: StateCache,
        commands: Commands,
        *,
        mode_switch_retries: int,
        mode_switch_wait_s: float,
    ) -> None:
        self._plugin = MissionRawAsync(system)
        self._direct = direct
        self._cache = cache
        self._call = commands
        self._retries = mode_switch_retries
        self._mode_wait_s = mode_switch_wait_s
        self._progress = (0, 0)  # MISSION_CURRENT as MAVSDK reports it: (item, count)
        self._finished = False
        loop = asyncio.get_running_loop()

        def on_reached(message: Any, _user_data: Any) -> None:  # MAVSDK's thread
            loop.call_soon_threadsafe(self._on_item_reached, message.fields_json)

        self._reached_handle: Any = direct.subscribe_message("MISSION_ITEM_REACHED", on_reached)

    def streams(self) -> list[Stream]:
        return [(self._plugin.subscribe_mission_progress, self._on_progress)]

    async def learn(self) -> None:
        """Download the mission on board: after an agent restart it is the only way to know its length."""
        with contextlib.suppress(MavsdkError, TimeoutError):
            async with asyncio.timeout(UPLOAD_TIMEOUT_S):
                items = await self._plugin.download_mission()
            if self._progress[1] == 0:
                self._progress = (self._progress[0], len(items))
                self._refresh_progress()

    def _on_progress(self, p: Any) -> None:
        self._progress = (int(p.current), int(p.total))
        self._refresh_progress()

    def _on_item_reached(self, fields_json: str) -> None:
        """PX4 keeps MISSION_CURRENT on the last item once the mission is done (and loiters):
        only MISSION_ITEM_REACHED of that item says it was reached."""
        with contextlib.suppress(ValueError, KeyError, TypeError):
            seq = int(json.loads(fields_json)["seq"])
            current, total = self._progress
            if total and seq == total - 1 and current == seq:
                self._finished = True
                self._refresh_progress()

    def _refresh_progress(self) -> None:
        current, total = self._progress
        self._cache.update(
            mission_current=total if self._finished else current, mission_total=total
        )

    async def upload(self, items: Sequence[MissionItem]) -> Result:
        raw = to_raw_items(items)
        result = Result.failure("upload mission: not tried")
        for attempt in range(1, UPLOAD_ATTEMPTS + 1):
            # The mission protocol times out on a busy or lossy link; a fresh transfer usually goes through.
            result = await self._call(
                "upload mission",
                lambda: self._plugin.upload_mission(raw),
                UPLOAD_TIMEOUT_S,
                attempts=1,
            )
            if result.ok or attempt == UPLOAD_ATTEMPTS:
                break
            log.warning("mission upload failed", attempt=attempt, error=result.message[:200])
            # PX4 still holds the broken transfer open and answers a new MISSION_COUNT with
            # "Busy" (MAV_MISSION_ERROR) until its protocol timeout drops it: wait that out.
            with contextlib.suppress(MavsdkError):
                await self._plugin.cancel_mission_upload()
            await asyncio.sleep(PX4_MISSION_TIMEOUT_S + 1.0)
        if result.ok:
            self._progress, self._finished = (0, len(raw)), False
            self._refresh_progress()
        return result

    async def start(self) -> Result:
        last = Result.failure("start mission: not tried")
        for attempt in range(1, self._retries + 1):
            last = await self._call("start mission", self._plugin.start_mission)
            if last.ok and await self._cache.wait_mode(FlightMode.MISSION, self._mode_wait_s):
                return Result.success(f"mission mode after {attempt} attempt(s)")
            log.info(
                "mission mode not reported yet: retrying",
                attempt=attempt,
                mode=self._cache.state.flight_mode,
                refused=None if last.ok else last.message[:120],
            )
            if not last.ok and attempt < self._retries:
                # PX4 refuses mission mode until its navigator has read a new upload back and
                # checked it (0.1-0.2 s on SITL, longer from a flight controller's SD card): an
                # immediate retry is refused as well.
                await asyncio.sleep(min(REFUSED_START_WAIT_S * 2 ** (attempt - 1), 2.0))
        return (
            last
            if not last.ok
            else Result.failure(
                f"autopilot stays in {self._cache.state.flight_mode} after {self._retries} starts"
            )
        )

    def close(self) -> None:
        if self._reached_handle is not None:
            self._direct.unsubscribe_message(self._reached_handle)
            self._reached_handle = None
