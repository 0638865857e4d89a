"""Strategic deconfliction: do two deliveries' 4-D volumes meet?

A delivery's volume is, for each leg out and back (``check.schedule``), the leg
seen from above grown by the horizontal buffer, its altitude band grown by the
vertical buffer, over the leg's time window widened by the time margin on both
sides. Two volumes meet where a leg of each is within twice the horizontal
buffer sideways and twice the vertical buffer in height while both windows are
open. Geometry is in one local frame (``check.leg_lines``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta

import shapely
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points

from skydrop_contracts.geo import GeoPoint, LocalProjection

from .check import LegWindow, leg_lines


@dataclass(frozen=True, slots=True)
class Margins:
    horizontal_m: float
    vertical_m: float
    time_s: float


@dataclass(frozen=True, slots=True)
class Flight:
    """A delivery flown from a departure: its points and its leg windows."""

    delivery_id: int
    points: Sequence[GeoPoint]
    windows: Sequence[LegWindow]


@dataclass(frozen=True, slots=True)
class Meeting:
    other_id: int
    lat: float
    lon: float
    alt_amsl: float
    at: datetime


@dataclass(frozen=True, slots=True)
class _Leg:
    line: BaseGeometry
    low: float
    high: float
    spans: tuple[tuple[datetime, datetime], ...]


def _legs(flight: Flight, projection: LocalProjection, pad: timedelta) -> list[_Leg]:
    lines = leg_lines(flight.points, projection)
    legs = []
    for index, line in enumerate(lines):
        a, b = flight.points[index].alt_amsl, flight.points[index + 1].alt_amsl
        window = flight.windows[index]
        spans = tuple((start - pad, end + pad) for start, end in (window.outbound, window.inbound))
        legs.append(_Leg(line, min(a, b), max(a, b), spans))
    return legs


def first_meeting(mine: Flight, others: Sequence[Flight], margins: Margins) -> Meeting | None:
    """Where and when ``mine`` first meets another flight's volume, or None."""
    projection = LocalProjection.at(mine.points[0])
    pad = timedelta(seconds=margins.time_s)
    own = _legs(mine, projection, pad)
    found: Meeting | None = None
    for other in others:
        for theirs in _legs(other, projection, pad):
            for leg in own:
                if max(leg.low - theirs.high, theirs.low - leg.high) >= 2 * margins.vertical_m:
                    continue
                if shapely.distance(leg.line, theirs.line) >= 2 * margins.horizontal_m:
                    continue
                for start, end in leg.spans:
                    for other_start, other_end in theirs.spans:
                        if start < other_end and other_start < end:
                            at = max(start, other_start)
                            if found is None or at < found.at:
                                p, q = nearest_points(leg.line, theirs.line)
                                lat, lon = projection.reproject((p.y + q.y) / 2, (p.x + q.x) / 2)
                                alt = (max(leg.low, theirs.low) + min(leg.high, theirs.high)) / 2
                                found = Meeting(other.delivery_id, lat, lon, alt, at)
    return found
