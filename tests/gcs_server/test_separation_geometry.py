"""Tactical separation, the pure part: distances, the minima with their hysteresis, the grid, who gives way."""

from __future__ import annotations

import random
from datetime import UTC, datetime, timedelta
from typing import Any

import pytest

from gcs_server.airspace import separation
from gcs_server.airspace.separation import (
    Change,
    Fix,
    Minima,
    Rank,
    SeparationWatch,
    Spacing,
    fix_of,
    is_lost,
    is_regained,
    spacing,
    yielding,
)
from skydrop_contracts.enums import AgentState
from skydrop_contracts.geo import LocalProjection
from skydrop_contracts.link import Telemetry

MINIMA = Minima(horizontal_m=30.0, vertical_m=15.0, hysteresis_m=5.0)
_FRAME = LocalProjection(36.3831, 127.3663, 72.0)


def at(
    vehicle_id: int, north: float, east: float, alt: float = 100.0, *, at_s: float = 0.0,
    frame: LocalProjection = _FRAME,
) -> Fix:  # fmt: skip
    lat, lon = frame.reproject(north, east)
    return Fix(vehicle_id, 100 + vehicle_id, lat, lon, alt, AgentState.ENROUTE, at_s)


def test_spacing_is_metres_sideways_and_signed_height() -> None:
    s = spacing(at(1, 0, 0, 100), at(2, 12, -16, 104))
    assert s.horizontal_m == pytest.approx(20.0, abs=0.01)
    assert s.vertical_m == pytest.approx(4.0)
    far_north = LocalProjection(69.65, 18.95)  # Tromsø: a degree of longitude is 39 km
    s = spacing(at(1, 0, 0, frame=far_north), at(2, 0, 25, frame=far_north))
    assert s.horizontal_m == pytest.approx(25.0, abs=0.01)


@pytest.mark.parametrize(
    ("horizontal_m", "vertical_m", "lost", "regained"),
    [
        (29.0, 14.0, True, False),
        (29.0, -14.0, True, False),
        (29.0, 15.0, False, False),  # on the vertical minimum: not lost, not yet regained
        (30.0, 0.0, False, False),
        (34.9, 0.0, False, False),  # within the hysteresis
        (35.0, 0.0, False, True),
        (0.0, 20.0, False, True),  # straight above, clear in height
        (0.0, -20.0, False, True),
    ],
)
def test_lost_inside_both_minima_regained_beyond_either_with_hysteresis(
    horizontal_m: float, vertical_m: float, lost: bool, regained: bool
) -> None:
    s = Spacing(horizontal_m, vertical_m)
    assert (is_lost(s, MINIMA), is_regained(s, MINIMA)) == (lost, regained)


def _fly_past(watch: SeparationWatch, *, lateral_m: float, height_m: float) -> list[Change]:
    """Vehicle 2 flies east past vehicle 1 (hovering), 2 m a step, ``lateral_m`` to the north."""
    changes = watch.update(at(1, 0, 0, 100))
    for step in range(101):
        east = -100.0 + 2.0 * step
        changes += watch.update(at(2, lateral_m, east, 100 + height_m, at_s=step))
        changes += watch.update(at(1, 0, 0, 100, at_s=step))
    return changes


def test_two_vehicles_passing_lose_and_regain_separation_once() -> None:
    watch = SeparationWatch(MINIMA)
    changes = _fly_past(watch, lateral_m=20.0, height_m=-5.0)
    assert [c.lost for c in changes] == [True, False]
    lost, regained = changes
    assert (lost.first.vehicle_id, lost.second.vehicle_id) == (1, 2)
    assert lost.spacing is not None and lost.spacing.horizontal_m < 30.0
    assert lost.spacing.vertical_m == pytest.approx(-5.0)  # the second vehicle is below
    # regained only past the hysteresis: 35 m, not 30 m
    assert regained.spacing is not None and 35.0 <= regained.spacing.horizontal_m < 37.0
    assert watch.conflicts() == set()


@pytest.mark.parametrize(("lateral_m", "height_m"), [(31.0, 0.0), (0.0, 15.0), (0.0, -16.0)])
def test_passing_outside_either_minimum_raises_nothing(lateral_m: float, height_m: float) -> None:
    assert _fly_past(SeparationWatch(MINIMA), lateral_m=lateral_m, height_m=height_m) == []


def test_a_vehicle_that_leaves_flight_or_goes_silent_ends_its_conflicts() -> None:
    watch = SeparationWatch(MINIMA)
    watch.update(at(1, 0, 0, at_s=0.0))
    assert [c.lost for c in watch.update(at(2, 25, 0, at_s=0.0))] == [True]
    assert [c.lost for c in watch.update(at(3, -25, 0, at_s=5.0))] == [True]
    assert watch.conflicts() == {(1, 2), (1, 3)}  # 2 and 3 are 50 m apart
    ended = watch.leave(1, "no longer in flight")
    assert [(c.lost, c.spacing, c.left_vehicle_id, c.why, c.second.vehicle_id) for c in ended] == [
        (False, None, 1, "no longer in flight", 2),
        (False, None, 1, "no longer in flight", 3),
    ]
    assert watch.conflicts() == set() and watch.fix(1) is None
    assert watch.leave(1, "again") == []
    # Back in the air; then 2, not heard from since 0 s, is let go.
    assert [c.lost for c in watch.update(at(1, 0, 0, at_s=6.0))] == [True, True]
    [silent] = watch.forget_before(3.0, "not heard from")
    assert (silent.first.vehicle_id, silent.second.vehicle_id) == (1, 2)
    assert (silent.lost, silent.left_vehicle_id, silent.why) == (False, 2, "not heard from")
    assert watch.conflicts() == {(1, 3)} and watch.fix(2) is None


def test_the_grid_finds_every_pair_a_brute_force_finds() -> None:
    """Every conflict, and only those, at the equator, in Korea and beyond the Arctic
    circle (the grid grows its cells when a vehicle farther north arrives)."""
    exact = Minima(horizontal_m=30.0, vertical_m=15.0, hysteresis_m=0.0)
    rng = random.Random(26)
    frames = [LocalProjection(0.5, 10.0), _FRAME, LocalProjection(69.65, 18.95)]
    watch = SeparationWatch(exact)
    latest: dict[int, Fix] = {}
    for step in range(1500):
        vid = rng.randrange(60)
        # Later on some vehicles jump to another frame: far moves, and a regrid northwards.
        frame = frames[vid // 20] if step > 300 else frames[0 if vid < 30 else 1]
        fix = at(vid, rng.uniform(-120, 120), rng.uniform(-120, 120), rng.uniform(80, 120),
                 frame=frame)  # fmt: skip
        watch.update(fix)
        latest[vid] = fix
        brute = {
            (a, b)
            for a in latest
            for b in latest
            if a < b and is_lost(spacing(latest[a], latest[b]), exact)
        }
        assert watch.conflicts() == brute, step


def test_a_position_is_compared_only_with_its_neighbours(monkeypatch: pytest.MonkeyPatch) -> None:
    """1000 vehicles over 30 km × 30 km: a new position costs a handful of comparisons."""
    watch = SeparationWatch(MINIMA)
    rng = random.Random(3)
    for vid in range(1000):
        watch.update(at(vid, rng.uniform(-15e3, 15e3), rng.uniform(-15e3, 15e3)))
    compared: list[tuple[Fix, Fix]] = []
    real = separation.spacing

    def counting(a: Fix, b: Fix) -> Spacing:
        compared.append((a, b))
        return real(a, b)

    monkeypatch.setattr(separation, "spacing", counting)
    watch.update(at(1000, 0, 0))
    assert len(compared) < 10


def _telemetry(**fields: Any) -> Telemetry:
    values: dict[str, Any] = {
        "seq": 1, "delivery_id": 7, "state": AgentState.ENROUTE, "lat_deg": 36.38,
        "lon_deg": 127.36, "alt_amsl_m": 100.0, "in_air": True, "autopilot_connected": True,
    }  # fmt: skip
    return Telemetry(**{**values, **fields})


@pytest.mark.parametrize(
    ("fields", "in_flight"),
    [
        ({}, True),
        ({"state": AgentState.HOLD}, True),  # holding in the air is traffic too
        ({"in_air": None}, True),  # not reported: the state decides
        ({"state": AgentState.LANDED}, False),
        ({"state": AgentState.RELEASING}, False),
        ({"state": AgentState.TAKEOFF, "in_air": False}, False),  # armed on the pad
        ({"delivery_id": None}, False),
        ({"alt_amsl_m": None}, False),
        ({"lat_deg": None}, False),
    ],
)
def test_in_flight_by_telemetry(fields: dict[str, Any], in_flight: bool) -> None:
    fix = fix_of(4, _telemetry(**fields), 12.5)
    assert (fix is not None) == in_flight
    if fix is not None:
        assert (fix.vehicle_id, fix.delivery_id, fix.alt_amsl, fix.at_s) == (4, 7, 100.0, 12.5)


_T0 = datetime(2030, 6, 1, 12, tzinfo=UTC)


@pytest.mark.parametrize(
    ("a", "b", "gives_way"),
    [
        (
            Rank(1, 5, _T0),
            Rank(2, 0, _T0 - timedelta(minutes=5)),
            2,
        ),  # lower priority, started first
        (Rank(1, 0, _T0), Rank(2, 0, _T0 + timedelta(seconds=1)), 2),  # a tie: the later start
        (Rank(3, 0, _T0 + timedelta(seconds=1)), Rank(2, 0, _T0), 3),
        (Rank(1, 2, _T0), Rank(2, 2, _T0), 2),  # started together: the higher id
        (Rank(1, 2, None), Rank(2, 2, _T0), 1),  # no start recorded counts as latest
        (Rank(1, -1, _T0), Rank(2, 3, None), 1),
    ],
)
def test_the_lower_priority_gives_way_then_the_later_start(
    a: Rank, b: Rank, gives_way: int
) -> None:
    assert yielding(a, b).delivery_id == gives_way
    assert yielding(b, a).delivery_id == gives_way
