"""Which of the delivery's fence zones a breach broke, for the ``geofence_breach`` event, and
which of them PX4 does not load.

PX4 says a breach only in words ("Geofence: approaching or outside geofence"), never which
area; the agent holds the zones it uploaded and where the vehicle was when the report came,
so it names them: the areas that position fails as PX4 checks them (inside every inclusion
area, outside every exclusion area; columns, no altitude).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import shapely

from skydrop_contracts.geo import GeoPoint, LocalProjection
from skydrop_contracts.link import FenceZone

#: Segments per quarter circle of a circular zone's outline (a 50 m circle is off by < 5 cm).
CIRCLE_QUAD_SEGS = 32


def _outline(zone: FenceZone, projection: LocalProjection) -> Any:
    if zone.vertices is not None:
        return shapely.Polygon([projection.project(v.lat, v.lon) for v in zone.vertices])
    assert zone.center is not None and zone.radius_m is not None
    centre = shapely.Point(projection.project(zone.center.lat, zone.center.lon))
    return centre.buffer(zone.radius_m, quad_segs=CIRCLE_QUAD_SEGS)


def broken_at(zones: Sequence[FenceZone], where: GeoPoint) -> list[FenceZone]:
    """The zones ``where`` breaks (outside a keep-in area, inside a keep-out zone)."""
    projection = LocalProjection.at(where)
    here = shapely.Point(0.0, 0.0)
    return [z for z in zones if bool(_outline(z, projection).covers(here)) != z.inclusion]


def breached_zones(zones: Sequence[FenceZone], where: GeoPoint) -> list[FenceZone]:
    """The zones ``where`` breaks.

    None broken there: the position is a telemetry sample older than PX4's check, taken just
    before the edge, so the zone whose edge is nearest is the one PX4 saw broken.
    """
    if not zones:
        return []
    broken = broken_at(zones, where)
    if broken:
        return broken
    projection = LocalProjection.at(where)
    here = shapely.Point(0.0, 0.0)
    outlines = [_outline(z, projection) for z in zones]
    nearest = min(range(len(zones)), key=lambda i: float(outlines[i].exterior.distance(here)))
    return [zones[nearest]]


def not_loaded(
    zones: Sequence[FenceZone],
    home: GeoPoint | None,
    where: GeoPoint | None,
    flying: bool,
    breach_action: int,
) -> list[FenceZone]:
    """The zones PX4 leaves out when it loads this fence (``Geofence::_updateFence``): an area
    home breaks, and, flying with a GF_ACTION, an area the vehicle breaks where it is now
    ("Geofence invalid, doesn't contain Home position" / "… current vehicle position")."""
    out = broken_at(zones, home) if home is not None else []
    if flying and breach_action != 0 and where is not None:
        out += [z for z in broken_at(zones, where) if z not in out]
    return out
