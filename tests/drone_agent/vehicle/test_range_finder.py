"""Range finder readings: below the minimum is "closer than that", not "no reading"."""

from __future__ import annotations

import math

import pytest

from drone_agent.vehicle.range_finder import RangeFinderReadings

MIN_M, MAX_M = 0.1, 12.0


def test_a_reading_in_range_is_the_distance_and_out_of_range_high_is_none() -> None:
    r = RangeFinderReadings()
    assert r.update(4.2, MIN_M, MAX_M) == 4.2
    assert r.update(12.5, MIN_M, MAX_M) is None  # too high: no surface in range
    assert r.update(math.nan, MIN_M, MAX_M) is None


def test_below_the_minimum_reads_as_the_minimum() -> None:
    """A lidar on a landed vehicle: the gear puts the pad closer than it measures."""
    r = RangeFinderReadings()
    assert r.update(0.04, MIN_M, MAX_M) == MIN_M
    assert r.update(-0.02, MIN_M, MAX_M) == MIN_M


@pytest.mark.parametrize("out_of_range", [math.nan, 655.05])
def test_out_of_range_right_after_a_reading_near_the_minimum_is_below_it(
    out_of_range: float,
) -> None:
    """NaN from drivers that flag "too close" that way; 655.05 m is PX4 SIH's negative distance
    wrapped by MAVLink's unsigned centimetres on a landed vehicle."""
    r = RangeFinderReadings()
    for d in (2.0, 0.8, 0.3, 0.12):  # the descent
        assert r.update(d, MIN_M, MAX_M) == d
    assert r.update(out_of_range, MIN_M, MAX_M) == MIN_M
    assert r.update(out_of_range, MIN_M, MAX_M) == MIN_M  # until it measures again
    assert r.update(1.5, MIN_M, MAX_M) == 1.5  # taken off
    assert r.update(out_of_range, MIN_M, MAX_M) is None  # from 1.5 m: really out of range
