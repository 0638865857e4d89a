"""Naming the fence zones a breach broke (``drone_agent.mission.fence``): PX4 never says
which area, the agent works it out from the zones it uploaded and where the vehicle is."""

from __future__ import annotations

from drone_agent.mission.fence import breached_zones
from skydrop_contracts.geo import GeoPoint, LocalProjection
from skydrop_contracts.link import FencePoint, FenceZone

HOME = GeoPoint(lat=36.3831, lon=127.3663, alt_amsl=72.0)
PROJ = LocalProjection.at(HOME)


def at(north_m: float, east_m: float) -> GeoPoint:
    lat, lon = PROJ.reproject(north_m, east_m)
    return GeoPoint(lat=lat, lon=lon, alt_amsl=HOME.alt_amsl + 30.0)


def corner(north_m: float, east_m: float) -> FencePoint:
    p = at(north_m, east_m)
    return FencePoint(lat=p.lat, lon=p.lon)


AREA = FenceZone(
    name="operating area",
    inclusion=True,
    vertices=[corner(-100, -100), corner(-100, 100), corner(100, 100), corner(100, -100)],
)
HELIPAD = FenceZone(name="helipad", inclusion=False, center=corner(50, 0), radius_m=10.0)
SCHOOL = FenceZone(
    name="school", inclusion=False, vertices=[corner(90, 90), corner(90, 130), corner(130, 110)]
)


def names(zones: list[FenceZone]) -> list[str]:
    return [z.name for z in zones]


def test_the_zones_a_position_breaks_are_named_in_the_fences_order() -> None:
    fence = [AREA, HELIPAD, SCHOOL]
    assert names(breached_zones(fence, at(-150, 0))) == ["operating area"]  # out of the area
    assert names(breached_zones(fence, at(52, 3))) == ["helipad"]  # in a keep-out circle
    assert names(breached_zones(fence, at(105, 105))) == ["operating area", "school"]


def test_a_position_taken_just_before_the_edge_names_the_nearest_zone() -> None:
    # Telemetry lags PX4's check: a sample still inside everything names the nearest edge.
    assert names(breached_zones([AREA, HELIPAD], at(0, 98))) == ["operating area"]
    assert names(breached_zones([AREA, HELIPAD], at(38, 0))) == ["helipad"]
    assert breached_zones([], at(0, 0)) == []
