"""Tactical separation: which vehicles in flight are too close to each other, now.

Two vehicles in flight have lost separation while they are closer than the
horizontal minimum sideways *and* closer than the vertical minimum in height.
They have it again once either distance is the hysteresis beyond its minimum,
or once one of them is no longer in flight (or no longer reports where it is).

``SeparationWatch`` keeps the latest position of every vehicle in flight in a
grid of cells one horizontal minimum tall and at least that wide, so a new
position is compared only with the vehicles of its own and the eight
neighbouring cells, and with those it is already in conflict with: the work per
telemetry message does not grow with the fleet. It is pure (no clock, no I/O);
what to do about a change is ``gcs_server.link.separation``'s. ``yielding`` says
which of two deliveries gives way.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import UTC, datetime

from skydrop_contracts.enums import AIRBORNE_STATES, AgentState
from skydrop_contracts.geo import EARTH_RADIUS_M
from skydrop_contracts.link import Telemetry

#: Agent states in which a vehicle is in the air: flying its delivery, or holding.
FLYING_STATES = AIRBORNE_STATES | {AgentState.HOLD}
#: The grid's longitude cells are sized for latitudes up to this (closer to a pole: wider cells).
_MAX_GRID_LAT_DEG = 89.0


@dataclass(frozen=True, slots=True)
class Minima:
    horizontal_m: float
    vertical_m: float
    #: Separation is regained only this far beyond either minimum.
    hysteresis_m: float


@dataclass(frozen=True, slots=True)
class Fix:
    """Where a vehicle in flight was, by its telemetry."""

    vehicle_id: int
    delivery_id: int
    lat: float
    lon: float
    alt_amsl: float
    state: AgentState
    #: When the GCS received it (a monotonic clock), s.
    at_s: float


@dataclass(frozen=True, slots=True)
class Spacing:
    horizontal_m: float
    #: Signed: the second vehicle's altitude minus the first's.
    vertical_m: float


@dataclass(frozen=True, slots=True)
class Change:
    """Separation of two vehicles lost (``lost``) or regained; ``first`` has the lower vehicle id."""

    lost: bool
    first: Fix
    second: Fix
    #: How far apart they are; None when it ended because one of them left the watch.
    spacing: Spacing | None
    #: The vehicle that left the watch, and why (``SeparationWatch.leave``).
    left_vehicle_id: int | None = None
    why: str = ""


def fix_of(vehicle_id: int, telemetry: Telemetry, at_s: float) -> Fix | None:
    """The vehicle's position if its telemetry says it is in flight on a delivery, else None.

    In flight: a delivery, an agent state in the air (``FLYING_STATES``), not reported on
    the ground (``in_air`` false), and a full position.
    """
    t = telemetry
    if (
        t.delivery_id is None
        or t.state not in FLYING_STATES
        or t.in_air is False
        or t.lat_deg is None
        or t.lon_deg is None
        or t.alt_amsl_m is None
    ):
        return None
    return Fix(vehicle_id, t.delivery_id, t.lat_deg, t.lon_deg, t.alt_amsl_m, t.state, at_s)


def spacing(a: Fix, b: Fix) -> Spacing:
    """Horizontal and vertical distance from ``a`` to ``b`` (local flat earth: exact to
    millimetres at the few hundred metres that matter here)."""
    d_lon = (b.lon - a.lon + 180.0) % 360.0 - 180.0
    north = math.radians(b.lat - a.lat) * EARTH_RADIUS_M
    east = math.radians(d_lon) * EARTH_RADIUS_M * math.cos(math.radians((a.lat + b.lat) / 2))
    return Spacing(math.hypot(north, east), b.alt_amsl - a.alt_amsl)


def is_lost(s: Spacing, minima: Minima) -> bool:
    return s.horizontal_m < minima.horizontal_m and abs(s.vertical_m) < minima.vertical_m


def is_regained(s: Spacing, minima: Minima) -> bool:
    return (
        s.horizontal_m >= minima.horizontal_m + minima.hysteresis_m
        or abs(s.vertical_m) >= minima.vertical_m + minima.hysteresis_m
    )


@dataclass(frozen=True, slots=True)
class Rank:
    """What decides which of two deliveries gives way."""

    delivery_id: int
    #: The parcel's priority (higher goes first).
    priority: int
    started_at: datetime | None


def yielding(a: Rank, b: Rank) -> Rank:
    """The delivery that holds: the lower parcel priority; on a tie the one started later
    (a start not yet recorded counts as latest), then the higher delivery id."""
    latest = datetime.max.replace(tzinfo=UTC)

    def order(r: Rank) -> tuple[int, datetime, int]:
        return (-r.priority, r.started_at or latest, r.delivery_id)

    return max(a, b, key=order)


_Cell = tuple[int, int]


class SeparationWatch:
    """The latest fix of every vehicle in flight, and the pairs that have lost separation."""

    def __init__(self, minima: Minima) -> None:
        self.minima = minima
        self._fixes: dict[int, Fix] = {}
        self._cell_of: dict[int, _Cell] = {}
        self._cells: dict[_Cell, set[int]] = {}
        #: Each vehicle's partners in a conflict (kept symmetric).
        self._partners: dict[int, set[int]] = {}
        # A cell is a horizontal minimum tall; its width in longitude is a horizontal
        # minimum at the highest latitude in the grid, wider below it, so two vehicles
        # closer than the minimum are always in the same or neighbouring cells.
        self._lat_step_deg = math.degrees(minima.horizontal_m / EARTH_RADIUS_M)
        self._lat_limit_deg = -1.0
        self._lon_step_deg = self._lat_step_deg

    def fix(self, vehicle_id: int) -> Fix | None:
        return self._fixes.get(vehicle_id)

    def fixes(self) -> list[Fix]:
        return list(self._fixes.values())

    def conflicts(self) -> set[tuple[int, int]]:
        """The pairs without separation, each as (lower vehicle id, higher)."""
        return {(a, b) for a, partners in self._partners.items() for b in partners if a < b}

    def update(self, fix: Fix) -> list[Change]:
        """Take the vehicle's new fix; the pairs it lost or regained separation with."""
        vid = fix.vehicle_id
        if abs(fix.lat) > self._lat_limit_deg:
            self._regrid(abs(fix.lat))
        self._fixes[vid] = fix
        self._place(vid, self._cell(fix))
        minima = self.minima
        changes: list[Change] = []
        partners = self._partners.get(vid, set())
        for other in sorted(partners):
            s = spacing(fix, self._fixes[other])
            if is_regained(s, minima):
                self._unpair(vid, other)
                changes.append(self._change(False, fix, self._fixes[other], s))
        for other in self._near(vid):
            if other in partners:
                continue
            s = spacing(fix, self._fixes[other])
            if is_lost(s, minima):
                self._pair(vid, other)
                changes.append(self._change(True, fix, self._fixes[other], s))
        return changes

    def leave(self, vehicle_id: int, why: str) -> list[Change]:
        """The vehicle is no longer in flight (or its position is no longer known)."""
        fix = self._fixes.pop(vehicle_id, None)
        if fix is None:
            return []
        cell = self._cell_of.pop(vehicle_id)
        self._cells[cell].discard(vehicle_id)
        if not self._cells[cell]:
            del self._cells[cell]
        changes = []
        for other in sorted(self._partners.get(vehicle_id, set())):
            self._unpair(vehicle_id, other)
            changes.append(self._change(False, fix, self._fixes[other], None, vehicle_id, why))
        self._partners.pop(vehicle_id, None)
        return changes

    def forget_before(self, at_s: float, why: str) -> list[Change]:
        """Let go of the vehicles whose latest fix is older than ``at_s``."""
        changes: list[Change] = []
        for fix in [f for f in self._fixes.values() if f.at_s < at_s]:
            changes += self.leave(fix.vehicle_id, why)
        return changes

    # ------------------------------------------------------------------ grid

    def _cell(self, fix: Fix) -> _Cell:
        return (
            math.floor(fix.lat / self._lat_step_deg),
            math.floor(fix.lon / self._lon_step_deg),
        )

    def _regrid(self, lat_deg: float) -> None:
        self._lat_limit_deg = min(_MAX_GRID_LAT_DEG, lat_deg + 1.0)
        self._lon_step_deg = self._lat_step_deg / math.cos(math.radians(self._lat_limit_deg))
        self._cells.clear()
        self._cell_of.clear()
        for vid, fix in self._fixes.items():
            self._place(vid, self._cell(fix))

    def _place(self, vehicle_id: int, cell: _Cell) -> None:
        old = self._cell_of.get(vehicle_id)
        if old == cell:
            return
        if old is not None:
            self._cells[old].discard(vehicle_id)
            if not self._cells[old]:
                del self._cells[old]
        self._cells.setdefault(cell, set()).add(vehicle_id)
        self._cell_of[vehicle_id] = cell

    def _near(self, vehicle_id: int) -> Iterator[int]:
        row, col = self._cell_of[vehicle_id]
        for d_row in (-1, 0, 1):
            for d_col in (-1, 0, 1):
                for other in self._cells.get((row + d_row, col + d_col), ()):
                    if other != vehicle_id:
                        yield other

    # ------------------------------------------------------------------ pairs

    def _pair(self, a: int, b: int) -> None:
        self._partners.setdefault(a, set()).add(b)
        self._partners.setdefault(b, set()).add(a)

    def _unpair(self, a: int, b: int) -> None:
        for x, y in ((a, b), (b, a)):
            partners = self._partners.get(x)
            if partners is not None:
                partners.discard(y)
                if not partners:
                    del self._partners[x]

    @staticmethod
    def _change(
        lost: bool, a: Fix, b: Fix, s: Spacing | None, left: int | None = None, why: str = ""
    ) -> Change:
        if a.vehicle_id < b.vehicle_id:
            return Change(lost, a, b, s, left, why)
        flipped = None if s is None else Spacing(s.horizontal_m, -s.vertical_m)
        return Change(lost, b, a, flipped, left, why)
