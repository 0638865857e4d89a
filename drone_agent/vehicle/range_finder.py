"""What a downward range finder's reading says about the surface below.

A reading within the sensor's ``[minimum, maximum]`` is the distance. Below
its minimum the surface is closer than it can measure, which is where most
lidars sit on a landed vehicle (a TFmini's 0.1 m minimum against a few
centimetres of gear): that reads as the minimum, an upper bound, instead of
"no reading", or a vehicle on the pad could never confirm it landed. Many
drivers report that case as out of range (NaN, or past the maximum) instead of
below the minimum, and PX4's SIH sends a negative distance that MAVLink's
unsigned centimetres wrap to 655 m; a surface cannot go from a hand's width
below the sensor to beyond its range in one reading, so out of range right
after a reading near the minimum is read as below the minimum too, until the
sensor measures again. Out of range otherwise (too high, no return) is None.
"""

from __future__ import annotations

import math

#: A reading within this of the sensor's minimum makes a following out-of-range one "too close".
NEAR_MINIMUM_M = 0.3


class RangeFinderReadings:
    def __init__(self) -> None:
        self._near_minimum = False

    def update(self, distance_m: float, minimum_m: float, maximum_m: float) -> float | None:
        """The distance to the surface (the minimum when closer than that); None without one."""
        if math.isnan(distance_m):
            return minimum_m if self._near_minimum else None
        if distance_m < minimum_m:
            self._near_minimum = True
            return minimum_m
        if distance_m <= maximum_m:
            self._near_minimum = distance_m <= minimum_m + NEAR_MINIMUM_M
            return distance_m
        return minimum_m if self._near_minimum else None
