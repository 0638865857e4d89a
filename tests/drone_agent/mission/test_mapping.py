"""Mission mapping: M and R exactly as docs/architecture.md states, altitudes AMSL end to end."""

from __future__ import annotations

import pytest

from drone_agent.mission import mapping
from drone_agent.mission.mapping import StepKind
from drone_agent.vehicle.base import NavCommand
from skydrop_contracts.geo import GeoPoint

DP = [
    GeoPoint(lat=36.0, lon=127.0, alt_amsl=72.0),
    GeoPoint(lat=36.001, lon=127.0, alt_amsl=110.0),
    GeoPoint(lat=36.002, lon=127.001, alt_amsl=105.0),
    GeoPoint(lat=36.003, lon=127.002, alt_amsl=84.0),
]


def test_outbound_is_takeoff_waypoints_land() -> None:
    m = mapping.outbound(DP)
    assert [s.kind for s in m] == [
        StepKind.TAKEOFF,
        StepKind.WAYPOINT,
        StepKind.WAYPOINT,
        StepKind.LAND,
    ]
    assert [s.point for s in m] == DP


def test_inbound_is_the_reverse_route() -> None:
    r = mapping.inbound(DP)
    assert [s.kind for s in r] == [
        StepKind.TAKEOFF,
        StepKind.WAYPOINT,
        StepKind.WAYPOINT,
        StepKind.LAND,
    ]
    assert [s.point for s in r] == [DP[3], DP[2], DP[1], DP[0]]


def test_two_points_fly_straight_from_takeoff_to_landing() -> None:
    assert [s.kind for s in mapping.outbound(DP[:2])] == [StepKind.TAKEOFF, StepKind.LAND]


def test_fewer_than_two_points_is_an_error() -> None:
    with pytest.raises(ValueError, match="at least two points"):
        mapping.outbound(DP[:1])


def test_items_keep_amsl_and_put_takeoff_and_approach_above_their_points() -> None:
    items = mapping.mission_items(
        mapping.outbound(DP), takeoff_height_m=10, approach_height_m=8, acceptance_radius_m=1.5
    )
    assert [i.command for i in items] == [
        NavCommand.TAKEOFF,
        NavCommand.WAYPOINT,
        NavCommand.WAYPOINT,
        NavCommand.WAYPOINT,
    ]
    assert [i.point.alt_amsl for i in items] == [
        82.0,
        110.0,
        105.0,
        92.0,
    ]  # roof 84 + 8, not home-relative
    assert (items[-1].point.lat, items[-1].point.lon) == (DP[-1].lat, DP[-1].lon)
    assert all(i.acceptance_radius_m == 1.5 for i in items)
    back = mapping.mission_items(
        mapping.inbound(DP), takeoff_height_m=10, approach_height_m=8, acceptance_radius_m=1.5
    )
    assert [i.point.alt_amsl for i in back] == [94.0, 105.0, 110.0, 80.0]


def test_the_route_waypoints_are_passed_wider_than_the_approach_point() -> None:
    """A waypoint between dp_1 and dp_n is flown past; the approach point over dp_n is where
    the landing starts, so only it keeps the tight radius."""
    items = mapping.mission_items(
        mapping.outbound(DP),
        takeoff_height_m=10,
        approach_height_m=8,
        acceptance_radius_m=1.0,
        waypoint_acceptance_radius_m=3.0,
    )
    assert [i.acceptance_radius_m for i in items[1:]] == [3.0, 3.0, 1.0]


def test_path_length_adds_the_legs() -> None:
    a = GeoPoint(lat=0.0, lon=0.0, alt_amsl=0.0)
    items = mapping.mission_items(
        mapping.outbound([a, GeoPoint(lat=0.0, lon=0.0009, alt_amsl=0.0)]),
        takeoff_height_m=30,
        approach_height_m=30,
        acceptance_radius_m=1,
    )
    # up 30 m, then ~100 m across at the same height
    assert mapping.path_length_m(items, a) == pytest.approx(30 + 100.08, abs=0.5)
