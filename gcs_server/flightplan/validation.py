"""Route rules: shape and altitude limits, and whether one battery covers the round trip.

A delivery flies ``M = {T(dp_1), W(dp_2), …, L(dp_n)}`` and, after the drop, the
return ``R`` back along the same points to ``dp_1``, all on one battery. The
estimate is deliberately conservative: each leg's climb or descent is timed
as if flown separately from its horizontal part, and every landing gets a
fixed allowance for the marker search and the slow final descent.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from pydantic import ValidationError

from skydrop_contracts.geo import GeoPoint, distance_3d_m, distance_m

from ..config import Settings


class RouteError(ValueError):
    """A route that breaks a rule; ``index`` is the 0-based delivery point at fault, if one is."""

    def __init__(self, message: str, index: int | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.index = index


@dataclass(frozen=True, slots=True)
class RouteLimits:
    alt_amsl_min_m: float
    alt_amsl_max_m: float
    max_height_above_start_m: float
    min_point_spacing_m: float
    max_points: int

    @classmethod
    def from_settings(cls, settings: Settings) -> RouteLimits:
        return cls(
            alt_amsl_min_m=settings.alt_amsl_min_m,
            alt_amsl_max_m=settings.alt_amsl_max_m,
            max_height_above_start_m=settings.max_height_above_start_m,
            min_point_spacing_m=settings.min_point_spacing_m,
            max_points=settings.max_route_points,
        )


@dataclass(frozen=True, slots=True)
class FlightEnvelope:
    """What one vehicle can fly on one battery."""

    flight_time_s: float
    cruise_speed_m_s: float
    climb_speed_m_s: float
    descent_speed_m_s: float
    battery_reserve_pct: float
    landing_allowance_s: float

    @property
    def usable_time_s(self) -> float:
        return self.flight_time_s * (1.0 - self.battery_reserve_pct / 100.0)


@dataclass(frozen=True, slots=True)
class RouteEstimate:
    #: One way, horizontal, dp_1 → dp_n, metres.
    length_m: float
    #: Out and back with both landings, seconds.
    round_trip_time_s: float


def point_label(index: int, count: int) -> str:
    role = "start" if index == 0 else "destination" if index == count - 1 else "waypoint"
    return f"point {index + 1} ({role})"


def to_points(triples: Sequence[Sequence[float]], where: str = "point") -> list[GeoPoint]:
    """GeoPoints from ``(lat, lon, alt_amsl)`` triples read from a file; RouteError names the bad one."""
    points = []
    for index, triple in enumerate(triples):
        try:
            lat, lon, alt = (float(value) for value in triple)
            points.append(GeoPoint(lat=lat, lon=lon, alt_amsl=alt))
        except (TypeError, ValueError, ValidationError) as exc:
            reason = (
                "; ".join(e["msg"] for e in exc.errors())
                if isinstance(exc, ValidationError)
                else str(exc)
            )
            raise RouteError(
                f"{where} {index + 1}: not a valid lat/lon/alt_amsl position ({reason})", index
            ) from None
    return points


def check_shape(points: Sequence[GeoPoint], limits: RouteLimits) -> None:
    """Count, altitude bounds and spacing; independent of the vehicle."""
    count = len(points)
    if count < 2:
        raise RouteError(
            f"a route needs at least 2 delivery points (start and destination), got {count}"
        )
    if count > limits.max_points:
        raise RouteError(f"a route has at most {limits.max_points} delivery points, got {count}")
    start_alt = points[0].alt_amsl
    for index, point in enumerate(points):
        label = point_label(index, count)
        if not limits.alt_amsl_min_m <= point.alt_amsl <= limits.alt_amsl_max_m:
            raise RouteError(
                f"{label}: altitude {point.alt_amsl:.1f} m AMSL is outside "
                f"[{limits.alt_amsl_min_m:.0f}, {limits.alt_amsl_max_m:.0f}] m",
                index,
            )
        height = point.alt_amsl - start_alt
        if height > limits.max_height_above_start_m:
            raise RouteError(
                f"{label}: {height:.1f} m above the start; the limit is {limits.max_height_above_start_m:.0f} m",
                index,
            )
        if index > 0:
            gap = distance_3d_m(points[index - 1], point)
            if gap < limits.min_point_spacing_m:
                raise RouteError(
                    f"{label} repeats the point before it ({gap:.2f} m apart; "
                    f"consecutive points must be at least {limits.min_point_spacing_m:g} m apart)",
                    index,
                )


def _leg_time_s(a: GeoPoint, b: GeoPoint, envelope: FlightEnvelope) -> float:
    climb = b.alt_amsl - a.alt_amsl
    vertical_speed = envelope.climb_speed_m_s if climb > 0 else envelope.descent_speed_m_s
    return distance_m(a, b) / envelope.cruise_speed_m_s + abs(climb) / vertical_speed


def length_m(points: Sequence[GeoPoint]) -> float:
    """One way, horizontal, metres."""
    return sum(distance_m(a, b) for a, b in zip(points, points[1:], strict=False))


def leg_times_s(points: Sequence[GeoPoint], envelope: FlightEnvelope) -> list[tuple[float, float]]:
    """Each leg's flight time (dp_i → dp_i+1, and back), seconds."""
    return [
        (_leg_time_s(a, b, envelope), _leg_time_s(b, a, envelope))
        for a, b in zip(points, points[1:], strict=False)
    ]


def estimate(points: Sequence[GeoPoint], envelope: FlightEnvelope) -> RouteEstimate:
    times = leg_times_s(points, envelope)
    outbound = sum(out for out, _ in times)
    inbound = sum(back for _, back in times)
    return RouteEstimate(
        length_m=length_m(points),
        round_trip_time_s=outbound + inbound + 2 * envelope.landing_allowance_s,
    )


def check_route(
    points: Sequence[GeoPoint], limits: RouteLimits, envelope: FlightEnvelope
) -> RouteEstimate:
    """All route rules for one vehicle; returns the estimate of an acceptable route."""
    check_shape(points, limits)
    result = estimate(points, envelope)
    if (
        not math.isfinite(result.round_trip_time_s)
        or result.round_trip_time_s > envelope.usable_time_s
    ):
        raise RouteError(
            f"the round trip needs about {result.round_trip_time_s / 60:.1f} min "
            f"({result.length_m / 1000:.2f} km each way) but the vehicle has "
            f"{envelope.usable_time_s / 60:.1f} min of flight time after its "
            f"{envelope.battery_reserve_pct:g}% battery reserve"
        )
    return result
