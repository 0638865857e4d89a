"""Which zones a delivery's vehicle carries as its PX4 geofence (``airspace.fence``)."""

from __future__ import annotations

from gcs_server.airspace.fence import fence_zones
from gcs_server.models.zone import Zone, ZoneKind
from skydrop_contracts.geo import GeoPoint, LocalProjection

HOME = GeoPoint(lat=36.3831, lon=127.3663, alt_amsl=72.0)
PROJ = LocalProjection.at(HOME)


def at(n: float, e: float, up: float = 0.0) -> GeoPoint:
    lat, lon = PROJ.reproject(n, e)
    return GeoPoint(lat=lat, lon=lon, alt_amsl=HOME.alt_amsl + up)


def circle(
    name: str, kind: ZoneKind, n: float, e: float, r: float, floor: float, top: float
) -> Zone:
    c = at(n, e)
    return Zone(
        name=name,
        kind=kind,
        geometry={"type": "circle", "center": {"lat": c.lat, "lon": c.lon}, "radius_m": r},
        floor_amsl_m=floor,
        ceiling_amsl_m=top,
    )


def square(name: str, kind: ZoneKind, half: float) -> Zone:
    corners = [at(half, half), at(half, -half), at(-half, -half), at(-half, half)]
    return Zone(
        name=name,
        kind=kind,
        geometry={"type": "polygon", "vertices": [{"lat": p.lat, "lon": p.lon} for p in corners]},
        floor_amsl_m=0.0,
        ceiling_amsl_m=500.0,
    )


ROUTE = [HOME, at(0, 100, 30), at(0, 200)]


def test_zones_a_column_fence_can_hold_for_this_route_go_on_board() -> None:
    zones = [
        circle("beside", ZoneKind.KEEP_OUT, 60, 100, 20, 0, 300),  # clear of the route: on board
        circle(
            "overflown", ZoneKind.KEEP_OUT, 0, 100, 20, 0, 80
        ),  # passed over: its column would breach
        circle("far above", ZoneKind.KEEP_OUT, 60, 0, 20, 400, 500),  # out of the flight's band
        circle("mast", ZoneKind.OBSTACLE, 60, 50, 2, 72, 120),  # known obstacles stay off
        square("area", ZoneKind.KEEP_IN, 400),  # holds the whole route: on board
        square("small area", ZoneKind.KEEP_IN, 50),  # does not: PX4 would need to be in both
    ]
    fence = fence_zones(zones, ROUTE)
    assert [(z.name, z.inclusion) for z in fence] == [("beside", False), ("area", True)]
    assert fence[0].radius_m == 20 and fence[1].vertices is not None and len(fence[1].vertices) == 4
