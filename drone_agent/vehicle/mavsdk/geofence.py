"""The vehicle's geofence over MAVSDK: upload the delivery's zones, set PX4's breach action,
and notice a breach.

The zones go up with MAVSDK's geofence plugin (the MAVLink fence mission type: a polygon's
vertices as FENCE_POLYGON_VERTEX items, circles as FENCE_CIRCLE items); an empty fence clears
the one on board, so a delivery never flies an older delivery's fence. ``GF_ACTION`` (0 none,
1 warning, 2 hold, 3 return, 4 terminate, 5 land) is set before the fence, and read back.

PX4 says a breach only in words: its health check's critical STATUSTEXT ("Geofence:
approaching or outside geofence", or the maximum distance / altitude variants), then its
failsafe switches modes. ``BreachWatch`` counts those texts.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

from mavsdk.asyncio.plugins.geofence import (
    Circle,
    FenceType,
    GeofenceAsync,
    GeofenceData,
    Point,
    Polygon,
)
from mavsdk.asyncio.plugins.param import ParamAsync

from skydrop_contracts.link import FenceZone

#: PX4's dataman holds this many fence items (DM_KEY_FENCE_POINTS_MAX); each polygon vertex and
#: each circle is one item.
PX4_FENCE_ITEMS = 64
#: The breach texts of PX4's geofence health check (HealthAndArmingChecks/checks/geofenceCheck.cpp).
BREACH_TEXTS = (
    "Geofence: approaching or outside geofence",
    "Geofence: exceeding maximum distance to Home",
    "Geofence: exceeding maximum altitude above Home",
)
#: Texts this close together are one breach (PX4 repeats its health report while it lasts).
BREACH_REPEAT_S = 10.0


class FenceError(ValueError):
    """A fence the vehicle cannot take."""


def fence_items(zones: Sequence[FenceZone]) -> int:
    return sum(len(z.vertices) if z.vertices is not None else 1 for z in zones)


def fence_data(zones: Sequence[FenceZone]) -> GeofenceData:
    """The zones as MAVSDK's geofence; raises ``FenceError`` when PX4 could not store them."""
    count = fence_items(zones)
    if count > PX4_FENCE_ITEMS:
        raise FenceError(
            f"the fence needs {count} items (polygon vertices and circles), "
            f"PX4 stores at most {PX4_FENCE_ITEMS}"
        )
    polygons, circles = [], []
    for zone in zones:
        kind = FenceType.INCLUSION if zone.inclusion else FenceType.EXCLUSION
        if zone.vertices is not None:
            polygons.append(Polygon([Point(p.lat, p.lon) for p in zone.vertices], kind))
        else:
            assert zone.center is not None and zone.radius_m is not None
            circles.append(Circle(Point(zone.center.lat, zone.center.lon), zone.radius_m, kind))
    return GeofenceData(polygons, circles)


async def upload(
    geofence: GeofenceAsync, params: ParamAsync, zones: Sequence[FenceZone], breach_action: int
) -> None:
    """Set GF_ACTION, then upload (or, with no zones, clear) the fence; raises MavsdkError or
    FenceError. Nothing is sent for a fence PX4 could not store."""
    data = fence_data(zones)
    await params.set_param_int("GF_ACTION", breach_action)
    if await params.get_param_int("GF_ACTION") != breach_action:
        raise FenceError(f"the autopilot did not keep GF_ACTION {breach_action}")
    if zones:
        await geofence.upload_geofence(data)
    else:
        await geofence.clear_geofence()


class BreachWatch:
    """Counts PX4's breach reports; ``count`` goes up once per breach."""

    def __init__(self) -> None:
        self.count = 0
        self.text = ""
        self._last_s = -1e9

    def on_text(self, text: str) -> bool:
        """A STATUSTEXT arrived; true when it starts a new breach."""
        text = text.strip()
        if not text.startswith(BREACH_TEXTS):
            return False
        now = time.monotonic()
        new = now - self._last_s > BREACH_REPEAT_S
        self._last_s = now
        if new:
            self.count += 1
            self.text = text
        return new
