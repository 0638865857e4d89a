"""The airspace capability: the fence, PX4's breach reports, obstacle scans.

Breach texts come from MAVSDK's status-text stream (``geofence.BreachWatch``),
OBSTACLE_DISTANCE through mavlink_direct (MAVSDK has no plugin for it); both fold into the
cached ``VehicleState`` through ``update``.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable, Sequence
from typing import Any

import structlog
from mavsdk.asyncio import MavsdkError, System
from mavsdk.asyncio.plugins.geofence import GeofenceAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.mavlink_direct import MavlinkDirect

from skydrop_contracts.link import FenceZone

from ..base import Result
from ..obstacle_sensor import ObstacleScan
from . import geofence
from .calls import Stream, resend_unanswered

log = structlog.get_logger(__name__)

FENCE_TIMEOUT_S = 30.0


class Airspace:
    def __init__(
        self,
        system: System,
        telemetry: TelemetryAsync,
        direct: MavlinkDirect,
        update: Callable[..., None],
    ) -> None:
        self._geofence = GeofenceAsync(system)
        self._params = ParamAsync(system)
        self._telemetry = telemetry
        self._direct = direct
        self._update = update
        self._breaches = geofence.BreachWatch()
        loop = asyncio.get_running_loop()

        def on_obstacles(message: Any, _user_data: Any) -> None:  # MAVSDK's thread
            loop.call_soon_threadsafe(self._on_obstacles, message.fields_json)

        self._handle = direct.subscribe_message("OBSTACLE_DISTANCE", on_obstacles)

    def streams(self) -> list[Stream]:
        return [(self._telemetry.subscribe_status_text, self._on_text)]

    def _on_text(self, status: Any) -> None:
        if self._breaches.on_text(str(status.text)):
            self._update(fence_breaches=self._breaches.count, fence_breach_text=self._breaches.text)

    def _on_obstacles(self, fields_json: str) -> None:
        scan = ObstacleScan.parse(fields_json, time.monotonic())
        if scan is not None:
            self._update(obstacles=scan)

    async def upload_fence(self, zones: Sequence[FenceZone], breach_action: int) -> Result:
        try:
            async with asyncio.timeout(FENCE_TIMEOUT_S):
                await resend_unanswered(
                    "fence upload",
                    lambda: geofence.upload(self._geofence, self._params, zones, breach_action),
                )
        except geofence.FenceError as exc:
            return Result.failure(f"fence refused: {exc}")
        except MavsdkError as exc:
            return Result.failure(f"fence upload: {exc}")
        except TimeoutError:
            return Result.failure(f"fence upload: no answer within {FENCE_TIMEOUT_S:.0f} s")
        log.info("fence uploaded", zones=len(zones), gf_action=breach_action)
        return Result.success(f"{len(zones)} zone(s), GF_ACTION {breach_action}")

    def close(self) -> None:
        if self._handle is not None:
            self._direct.unsubscribe_message(self._handle)
            self._handle = None
