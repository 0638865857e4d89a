"""Does a route keep clear of the zones and obstacles active while it is flown?

A route is flown as straight legs between its delivery points (the agent's
mission M, ``drone_agent/mission/mapping.py``), out and then back (R, the same
legs reversed). A leg violates

- a keep-out zone or an obstacle if, where it passes within the horizontal
  buffer of the outline, its altitude comes within the vertical buffer of the
  band from floor to ceiling;
- the keep-in areas, when any is active, if no single one holds the whole leg
  at least the horizontal buffer inside its edge and the vertical buffer below
  its ceiling.

A pad on an obstacle's roof (dp_n on the hand-over building) is where the
vehicle lands: the leg to or from it is checked against that obstacle without
buffers, so it may touch the roof but not pass through the building.

Each zone counts only while the leg is flown: the outbound legs from the
departure, the return legs after the drop; ``FlightSchedule`` says when.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from skydrop_contracts.geo import GeoPoint, LocalProjection

from ..flightplan.validation import point_label
from ..models.zone import Zone, ZoneKind
from .shapes import footprints

#: A pad this close below an obstacle's top counts as on its roof, metres.
ROOF_TOLERANCE_M = 0.5


@dataclass(frozen=True, slots=True)
class Buffers:
    horizontal_m: float
    vertical_m: float


@dataclass(frozen=True, slots=True)
class LegWindow:
    """When leg ``index`` (points index → index + 1) is flown out and back."""

    outbound: tuple[datetime, datetime]
    inbound: tuple[datetime, datetime]


@dataclass(frozen=True, slots=True)
class Violation:
    zone_id: int | None
    zone_name: str
    leg: int
    direction: str
    message: str

    def as_body(self) -> dict[str, object]:
        """As an API error or an event lists it."""
        return {"zone_id": self.zone_id, "zone_name": self.zone_name, "leg": self.leg,
                "direction": self.direction, "message": self.message}  # fmt: skip


def schedule(
    departure: datetime, leg_times_s: Sequence[tuple[float, float]], turnaround_s: float
) -> list[LegWindow]:
    """Leg windows from the legs' (outbound, return) durations and the time spent at the drop."""
    starts, t = [], 0.0
    for out_s, _ in leg_times_s:
        starts.append((t, t + out_s))
        t += out_s
    t += turnaround_s
    back: list[tuple[float, float]] = [(0.0, 0.0)] * len(leg_times_s)
    for index in reversed(range(len(leg_times_s))):
        back_s = leg_times_s[index][1]
        back[index] = (t, t + back_s)
        t += back_s

    def at(s: float) -> datetime:
        return departure + timedelta(seconds=s)

    return [
        LegWindow((at(a), at(b)), (at(c), at(d)))
        for (a, b), (c, d) in zip(starts, back, strict=True)
    ]


def leg_lines(points: Sequence[GeoPoint], projection: LocalProjection) -> list[BaseGeometry]:
    """Each leg seen from above in the projection's frame (x east, y north)."""
    north, east = projection.project_arrays(
        np.array([p.lat for p in points]), np.array([p.lon for p in points])
    )
    xy = np.column_stack((east, north))
    lines = list(shapely.linestrings(np.stack((xy[:-1], xy[1:]), axis=1)))
    # A vertical leg (a climb above the pad) is a point seen from above.
    vertical = np.flatnonzero(np.hypot(*(xy[1:] - xy[:-1]).T) < 1e-6)
    for leg in vertical.tolist():
        lines[leg] = shapely.Point(xy[leg])
    return lines


def _alt_range(
    line: BaseGeometry, inside: BaseGeometry, alt_a: float, alt_b: float
) -> tuple[float, float] | None:
    """Lowest and highest altitude of the leg over ``inside``, or None if it never is over it."""
    part = line.intersection(inside)
    if part.is_empty:
        return None
    if isinstance(line, shapely.Point):
        return min(alt_a, alt_b), max(alt_a, alt_b)
    coords = shapely.get_coordinates(part)
    fractions = shapely.line_locate_point(line, shapely.points(coords), normalized=True)
    alts = alt_a + (alt_b - alt_a) * np.asarray(fractions)
    return float(alts.min()), float(alts.max())


class Airspace:
    """The zones of one flight in the route's local frame, indexed for leg queries."""

    def __init__(self, zones: Sequence[Zone], reference: GeoPoint, buffers: Buffers) -> None:
        self.projection = LocalProjection.at(reference)
        self.buffers = buffers
        self.blocking = [z for z in zones if z.kind is not ZoneKind.KEEP_IN]
        self.keep_in = [z for z in zones if z.kind is ZoneKind.KEEP_IN]
        self.outlines = footprints([z.geometry for z in self.blocking], self.projection)
        self.tree = shapely.STRtree(self.outlines)
        self._grown: dict[int, BaseGeometry] = {}
        self.keep_in_shrunk = footprints(
            [z.geometry for z in self.keep_in], self.projection, -buffers.horizontal_m
        )

    def _grown_outline(self, zone_index: int) -> BaseGeometry:
        # Grown only when a leg comes near (most zones never do), with round corners: "within
        # the buffer" as the index's dwithin query means it.
        if zone_index not in self._grown:
            outline = self.outlines[zone_index]
            self._grown[zone_index] = shapely.buffer(outline, self.buffers.horizontal_m)
        return self._grown[zone_index]

    def candidates(self, lines: Sequence[BaseGeometry]) -> tuple[list[int], list[int]]:
        """(leg, zone) pairs where the leg passes within the horizontal buffer of the outline."""
        legs, zones = self.tree.query(
            lines, predicate="dwithin", distance=self.buffers.horizontal_m
        )
        return legs.tolist(), zones.tolist()

    def _blocking_hit(
        self, zone_index: int, line: BaseGeometry, a: GeoPoint, b: GeoPoint, pad: GeoPoint | None
    ) -> tuple[float, float, float, float] | None:
        """(leg low, leg high, band low, band high) where the leg meets the zone, or None."""
        zone = self.blocking[zone_index]
        outline = self.outlines[zone_index]
        on_roof = (
            pad is not None
            and zone.kind is ZoneKind.OBSTACLE
            and pad.alt_amsl >= zone.ceiling_amsl_m - ROOF_TOLERANCE_M
            and outline.covers(shapely.Point(self.projection.project(pad.lat, pad.lon)[::-1]))
        )
        if on_roof:
            seen = _alt_range(line, outline, a.alt_amsl, b.alt_amsl)
            low, high = zone.floor_amsl_m, zone.ceiling_amsl_m - ROOF_TOLERANCE_M
        else:
            seen = _alt_range(line, self._grown_outline(zone_index), a.alt_amsl, b.alt_amsl)
            low = zone.floor_amsl_m - self.buffers.vertical_m
            high = zone.ceiling_amsl_m + self.buffers.vertical_m
        if seen is None or seen[1] < low or seen[0] > high:
            return None
        return seen[0], seen[1], low, high

    def violations(
        self, points: Sequence[GeoPoint], windows: Sequence[LegWindow]
    ) -> list[Violation]:
        """Every (leg, zone) clash in flight order: the outbound legs, then the return legs."""
        lines = leg_lines(points, self.projection)
        found: dict[tuple[int, int, int], Violation] = {}
        for leg, zone_index in zip(*self.candidates(lines), strict=True):
            a, b = points[leg], points[leg + 1]
            pad = b if leg + 2 == len(points) else a if leg == 0 else None
            hit = self._blocking_hit(zone_index, lines[leg], a, b, pad)
            if hit is None:
                continue
            zone = self.blocking[zone_index]
            for direction, window in _directions(windows[leg]):
                if zone.active_during(*window):
                    verb = "comes too close to" if zone.kind is ZoneKind.OBSTACLE else "crosses"
                    found[_order(direction, leg, zone.id)] = Violation(
                        zone.id,
                        zone.name,
                        leg + 1,
                        direction,
                        f"{_leg(leg, len(points), direction)} {verb} {_describe(zone)}: it flies "
                        f"{hit[0]:.0f}–{hit[1]:.0f} m AMSL within {self.buffers.horizontal_m:g} m "
                        f"of it and must stay outside {hit[2]:.0f}–{hit[3]:.0f} m AMSL there",
                    )
        found.update(self._keep_in_violations(points, lines, windows))
        return [found[key] for key in sorted(found)]

    def _keep_in_violations(
        self,
        points: Sequence[GeoPoint],
        lines: Sequence[BaseGeometry],
        windows: Sequence[LegWindow],
    ) -> dict[tuple[int, int, int], Violation]:
        found: dict[tuple[int, int, int], Violation] = {}
        for leg, line in enumerate(lines):
            low = min(points[leg].alt_amsl, points[leg + 1].alt_amsl)
            top = max(points[leg].alt_amsl, points[leg + 1].alt_amsl)
            for direction, window in _directions(windows[leg]):
                active = [
                    (zone, area)
                    for zone, area in zip(self.keep_in, self.keep_in_shrunk, strict=True)
                    if zone.active_during(*window)
                ]
                if not active or any(
                    area.covers(line)
                    and zone.floor_amsl_m <= low
                    and top <= zone.ceiling_amsl_m - self.buffers.vertical_m
                    for zone, area in active
                ):
                    continue
                names = ", ".join(_describe(zone) for zone, _ in active)
                found[_order(direction, leg, 0)] = Violation(
                    None,
                    names,
                    leg + 1,
                    direction,
                    f"{_leg(leg, len(points), direction)} leaves the keep-in area ({names}): "
                    f"it must stay {self.buffers.horizontal_m:g} m inside the edge and "
                    f"{self.buffers.vertical_m:g} m below the ceiling",
                )
        return found


def _directions(window: LegWindow) -> tuple[tuple[str, tuple[datetime, datetime]], ...]:
    return (("outbound", window.outbound), ("return", window.inbound))


def _order(direction: str, leg: int, zone_id: int | None) -> tuple[int, int, int]:
    # The return flies the legs last to first.
    return (0, leg, zone_id or 0) if direction == "outbound" else (1, -leg, zone_id or 0)


def _leg(leg: int, count: int, direction: str) -> str:
    return f"leg {leg + 1} ({point_label(leg, count)} → {point_label(leg + 1, count)}, {direction})"


def _describe(zone: Zone) -> str:
    what = (
        "obstacle"
        if zone.kind is ZoneKind.OBSTACLE
        else zone.kind.value.replace("_", "-") + " zone"
    )
    return f"{what} {zone.name!r} (zone {zone.id})"
