"""Mission mapping: delivery points → outbound mission M and return mission R.

docs/architecture.md, with ``DP = (dp_1 … dp_n)`` (AMSL altitudes)::

    M = {T(dp_1), W(dp_2), …, W(dp_{n-1}), L(dp_n)}
    R = {T(dp_n), W(dp_{n-1}), …, W(dp_2), L(dp_1)}

``mission_items`` turns the steps into what the autopilot flies, still AMSL
(MAV_FRAME_GLOBAL_INT, never relative to home: the roof is higher than the
pad). ``T(dp)`` becomes a take-off to ``takeoff_height_m`` above ``dp``; each
``W(dp)`` a waypoint at ``dp``; ``L(dp)`` a waypoint ``approach_height_m``
above ``dp`` (the approach point), after which the agent's landing phase
takes over (vision landing, or a position landing on ``dp``). So item ``i``
of the uploaded mission is step ``i`` of M or R.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

from skydrop_contracts.geo import GeoPoint, distance_3d_m

from ..vehicle.base import MissionItem, NavCommand


class StepKind(StrEnum):
    TAKEOFF = "T"
    WAYPOINT = "W"
    LAND = "L"


@dataclass(frozen=True, slots=True)
class Step:
    kind: StepKind
    point: GeoPoint

    def __str__(self) -> str:
        return f"{self.kind}({self.point.lat:.7f}, {self.point.lon:.7f}, {self.point.alt_amsl:.1f})"


def _check(points: Sequence[GeoPoint]) -> None:
    if len(points) < 2:
        raise ValueError("a delivery needs at least two points: the start and the destination")


def outbound(points: Sequence[GeoPoint]) -> list[Step]:
    """M: take off at dp_1, fly dp_2 … dp_{n-1}, land at dp_n."""
    _check(points)
    return [
        Step(StepKind.TAKEOFF, points[0]),
        *(Step(StepKind.WAYPOINT, p) for p in points[1:-1]),
        Step(StepKind.LAND, points[-1]),
    ]


def inbound(points: Sequence[GeoPoint]) -> list[Step]:
    """R: take off at dp_n, fly dp_{n-1} … dp_2, land at dp_1."""
    _check(points)
    return outbound(list(reversed(points)))


def approach_point(point: GeoPoint, approach_height_m: float) -> GeoPoint:
    return GeoPoint(lat=point.lat, lon=point.lon, alt_amsl=point.alt_amsl + approach_height_m)


def mission_items(
    steps: Sequence[Step],
    *,
    takeoff_height_m: float,
    approach_height_m: float,
    acceptance_radius_m: float,
    waypoint_acceptance_radius_m: float | None = None,
) -> list[MissionItem]:
    """The autopilot mission for M or R; the final L becomes its approach point.

    The route's waypoints take ``waypoint_acceptance_radius_m`` (default: the approach
    point's ``acceptance_radius_m``): a vehicle passes them, it stops only at the approach."""
    passing = (
        acceptance_radius_m
        if waypoint_acceptance_radius_m is None
        else waypoint_acceptance_radius_m
    )
    items: list[MissionItem] = []
    for step in steps:
        if step.kind is StepKind.TAKEOFF:
            target = GeoPoint(
                lat=step.point.lat,
                lon=step.point.lon,
                alt_amsl=step.point.alt_amsl + takeoff_height_m,
            )
            items.append(MissionItem(NavCommand.TAKEOFF, target, acceptance_radius_m))
        elif step.kind is StepKind.WAYPOINT:
            items.append(MissionItem(NavCommand.WAYPOINT, step.point, passing))
        else:
            items.append(
                MissionItem(
                    NavCommand.WAYPOINT,
                    approach_point(step.point, approach_height_m),
                    acceptance_radius_m,
                )
            )
    return items


def path_length_m(items: Sequence[MissionItem], start: GeoPoint) -> float:
    """Length of the flown path from ``start`` through the items (3-D, metres)."""
    length = 0.0
    here = start
    for item in items:
        length += distance_3d_m(here, item.point)
        here = item.point
    return length
