"""Route rules and the round-trip flight-time estimate (pure functions), with a hypothesis fuzz."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcs_server.config import Settings
from gcs_server.flightplan.validation import (
    FlightEnvelope,
    RouteError,
    RouteLimits,
    check_route,
    estimate,
    to_points,
)
from skydrop_contracts.geo import GeoPoint, LocalProjection, Ned, distance_3d_m

LIMITS = RouteLimits.from_settings(Settings(_env_file=None))
PAPER = FlightEnvelope(
    flight_time_s=21 * 60,
    cruise_speed_m_s=10.0,
    climb_speed_m_s=2.5,
    descent_speed_m_s=1.5,
    battery_reserve_pct=20.0,
    landing_allowance_s=60.0,
)
HOME = GeoPoint(lat=36.3831, lon=127.3663, alt_amsl=72.0)


def offset(north_m: float, east_m: float, up_m: float = 0.0, base: GeoPoint = HOME) -> GeoPoint:
    return LocalProjection.at(base).to_geo(Ned(north_m, east_m, -up_m))


def test_estimate_counts_out_and_back_climbs_descents_and_both_landings() -> None:
    points = [HOME, offset(0, 0, 30), offset(1000, 0, 30), offset(1000, 0, 12)]
    result = estimate(points, PAPER)
    assert result.length_m == pytest.approx(1000, rel=1e-3)
    # out: climb 30 m at 2.5, 1000 m at 10, descend 18 m at 1.5; back: climb 18 at 2.5, 1000 m, descend 30 at 1.5
    expected = (30 / 2.5 + 100 + 18 / 1.5) + (18 / 2.5 + 100 + 30 / 1.5) + 2 * 60
    assert result.round_trip_time_s == pytest.approx(expected, rel=1e-3)


def test_route_just_inside_the_battery_is_accepted_and_just_outside_refused() -> None:
    usable = PAPER.usable_time_s  # 1008 s
    # A flat route at cruise altitude: time = 2 * d / 10 + 2 * (30 / 2.5 + 30 / 1.5) + 120
    fixed = 2 * (30 / 2.5 + 30 / 1.5) + 120
    longest_m = (usable - fixed) / 2 * 10
    inside = [HOME, offset(0, 0, 30), offset(longest_m - 5, 0, 30), offset(longest_m - 5, 0, 0)]
    outside = [HOME, offset(0, 0, 30), offset(longest_m + 5, 0, 30), offset(longest_m + 5, 0, 0)]
    check_route(inside, LIMITS, PAPER)
    with pytest.raises(
        RouteError, match=r"round trip needs about .* min .* after its 20% battery reserve"
    ):
        check_route(outside, LIMITS, PAPER)


@pytest.mark.parametrize(
    ("points", "message", "index"),
    [
        ([HOME], "at least 2 delivery points", None),
        ([HOME, HOME], r"point 2 \(destination\) repeats the point before it", 1),
        ([HOME, offset(0.3, 0.3), offset(50, 0)], "repeats the point before it", 1),
        (
            [HOME, offset(0, 0, 121), offset(50, 0)],
            r"121.0 m above the start; the limit is 120 m",
            1,
        ),
        ([HOME, GeoPoint(lat=36.3835, lon=127.3663, alt_amsl=-460.0)], "outside", 1),
        ([GeoPoint(lat=36.3831, lon=127.3663, alt_amsl=5100.0), offset(50, 0)], "outside", 0),
    ],
)
def test_shape_errors_name_the_point(
    points: list[GeoPoint], message: str, index: int | None
) -> None:
    with pytest.raises(RouteError, match=message) as caught:
        check_route(points, LIMITS, PAPER)
    assert caught.value.index == index


def test_too_many_points() -> None:
    points = [offset(10 * i, 0) for i in range(LIMITS.max_points + 1)]
    with pytest.raises(RouteError, match="at most 200"):
        check_route(points, LIMITS, PAPER)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 91.0, -90.5, "x", None])
def test_positions_read_from_files_reject_nan_infinity_and_range(bad: object) -> None:
    with pytest.raises(RouteError, match="position 2: not a valid lat/lon/alt_amsl"):
        to_points([(36.0, 127.0, 10.0), (bad, 127.0, 10.0)], where="position")  # type: ignore[list-item]


finite = st.floats(allow_nan=False, allow_infinity=False)
anything = st.one_of(st.floats(), st.integers(-(10**6), 10**6), st.none(), st.text(max_size=3))
raw_point = st.tuples(anything, anything, anything)
near_home = st.builds(
    lambda n, e, u: (offset(n, e, u).lat, offset(n, e, u).lon, offset(n, e, u).alt_amsl),
    st.floats(-3000, 3000),
    st.floats(-3000, 3000),
    st.floats(-20, 150),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.one_of(raw_point, near_home, st.tuples(finite, finite, finite)), max_size=8))
def test_fuzzed_input_is_either_refused_with_a_reason_or_safe_to_fly(
    raw: list[tuple[object, object, object]],
) -> None:
    """Any input ends in RouteError with a message, or in a route that satisfies every rule."""
    try:
        points = to_points(raw)  # type: ignore[arg-type]
        result = check_route(points, LIMITS, PAPER)
    except RouteError as exc:
        assert exc.message
        assert exc.index is None or 0 <= exc.index < len(raw)
        return
    assert 2 <= len(points) <= LIMITS.max_points
    for point in points:
        assert -90 <= point.lat <= 90 and -180 <= point.lon <= 180
        assert LIMITS.alt_amsl_min_m <= point.alt_amsl <= LIMITS.alt_amsl_max_m
        assert point.alt_amsl - points[0].alt_amsl <= LIMITS.max_height_above_start_m
    for a, b in zip(points, points[1:], strict=False):
        assert distance_3d_m(a, b) >= LIMITS.min_point_spacing_m
    assert math.isfinite(result.round_trip_time_s)
    assert result.round_trip_time_s <= PAPER.usable_time_s


plausible_route = st.lists(near_home, min_size=2, max_size=8).map(lambda raw: to_points(raw))


@settings(max_examples=200, deadline=None)
@given(plausible_route)
def test_the_round_trip_estimate_is_direction_free_and_grows_with_detours(
    points: list[GeoPoint],
) -> None:
    """Out and back is the same flight both ways round; an extra waypoint never makes it shorter."""
    forward = estimate(points, PAPER).round_trip_time_s
    assert estimate(points[::-1], PAPER).round_trip_time_s == pytest.approx(forward, rel=1e-9)
    detour = [points[0], offset(150, -80, 40, base=points[0]), *points[1:]]
    assert estimate(detour, PAPER).round_trip_time_s >= forward - 1e-6


@settings(max_examples=200, deadline=None)
@given(plausible_route)
def test_plausible_routes_are_accepted_exactly_when_every_rule_holds(
    points: list[GeoPoint],
) -> None:
    rules_hold = (
        all(
            distance_3d_m(a, b) >= LIMITS.min_point_spacing_m
            for a, b in zip(points, points[1:], strict=False)
        )
        and all(p.alt_amsl - points[0].alt_amsl <= LIMITS.max_height_above_start_m for p in points)
        and estimate(points, PAPER).round_trip_time_s <= PAPER.usable_time_s
    )
    try:
        check_route(points, LIMITS, PAPER)
    except RouteError:
        assert not rules_hold
    else:
        assert rules_hold
