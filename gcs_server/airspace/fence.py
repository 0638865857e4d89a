"""The zones a delivery's vehicle carries as its geofence (``assign_delivery.fence``).

PX4's fence areas are columns from the ground up with no floor or ceiling, and PX4 must be
inside *every* inclusion area at once; the GCS's zones have altitude bands and a route needs
only one keep-in area. So a zone goes on board only where the column says the same as the
zone for this route:

- a keep-out zone whose band reaches the altitudes the delivery flies (its pads up to its
  highest point plus ``climb_margin_m``), and whose footprint no leg crosses: a leg the route
  check let pass over or under a zone would breach its column;
- a keep-in area that holds the whole route seen from above.

A zone written while the delivery is in flight that the route now flies into (``enforced``:
the route check's violations) goes on board even where a leg crosses it: PX4 is to stop the
vehicle at its edge (GF_ACTION), not let it through.

Known obstacles (buildings, masts) stay off: the destination pad is often on one's roof.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import shapely

from skydrop_contracts.geo import GeoPoint, LocalProjection
from skydrop_contracts.link import FenceZone

from ..models.zone import Zone, ZoneKind
from .check import leg_lines
from .shapes import footprints

#: Above its highest point a delivery still climbs (PX4's take-off and approach heights).
CLIMB_MARGIN_M = 30.0


def fence_zones(
    zones: Sequence[Zone],
    points: Sequence[GeoPoint],
    climb_margin_m: float = CLIMB_MARGIN_M,
    enforced: Collection[int] = (),
) -> list[FenceZone]:
    candidates = [z for z in zones if z.kind is not ZoneKind.OBSTACLE]
    if not candidates:
        return []
    projection = LocalProjection.at(points[0])
    outlines = footprints([z.geometry for z in candidates], projection)
    legs = leg_lines(points, projection)
    route = shapely.union_all(legs)
    low = min(p.alt_amsl for p in points)
    high = max(p.alt_amsl for p in points) + climb_margin_m
    out = []
    for zone, outline in zip(candidates, outlines, strict=True):
        if zone.id in enforced:
            keep = True
        elif zone.kind is ZoneKind.KEEP_IN:
            keep = bool(outline.contains(route))
        else:
            reaches = zone.floor_amsl_m <= high and zone.ceiling_amsl_m >= low
            keep = reaches and not outline.intersects(route)
        if keep:
            out.append(_fence_zone(zone))
    return out


def _fence_zone(zone: Zone) -> FenceZone:
    g = zone.geometry
    inclusion = zone.kind is ZoneKind.KEEP_IN
    if g["type"] == "circle":
        return FenceZone(
            name=zone.name, inclusion=inclusion, center=g["center"], radius_m=g["radius_m"]
        )
    vertices = [{"lat": v["lat"], "lon": v["lon"]} for v in g["vertices"]]
    if len(vertices) > 3 and vertices[0] == vertices[-1]:
        vertices.pop()  # PX4's polygon closes itself
    return FenceZone(name=zone.name, inclusion=inclusion, vertices=vertices)
