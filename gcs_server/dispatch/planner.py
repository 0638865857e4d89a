"""Assign queued parcels to available vehicles.

Parcels are taken in queue order (priority, then age). Each goes to the vehicle
whose home pad is nearest its destination pad among those that are free in
this plan, carry its weight and have the battery for the round trip with the
reserve kept; ties go to the larger battery margin. Every parcel left over
gets the reason.

A dispatch route climbs over the home pad to the cruise altitude, flies
straight to the destination pad and descends onto it (dp_1 … dp_4); its times
are those of ``flightplan.validation.estimate``, computed for all vehicles at
once with numpy so that a thousand parcels over a hundred vehicles take
milliseconds. The chosen route is confirmed with the scalar ``estimate``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime

import numpy as np

from skydrop_contracts.geo import GeoPoint, LocalProjection

from ..flightplan.validation import FlightEnvelope, estimate


@dataclass(frozen=True, slots=True)
class Candidate:
    """A vehicle free for dispatch."""

    vehicle_id: int
    name: str
    home: GeoPoint
    max_payload_kg: float
    envelope: FlightEnvelope
    #: The battery it last reported, %; None: assume a full one.
    battery_pct: float | None

    @property
    def usable_s(self) -> float:
        """Flight time left for a delivery, keeping the reserve."""
        charge = 1.0 if self.battery_pct is None else min(self.battery_pct, 100.0) / 100.0
        return self.envelope.flight_time_s * (charge - self.envelope.battery_reserve_pct / 100.0)


@dataclass(frozen=True, slots=True)
class QueuedParcel:
    parcel_id: int
    tracking_code: str
    weight_kg: float
    priority: int
    created_at: datetime
    pad_name: str
    destination: GeoPoint


@dataclass(frozen=True, slots=True)
class Assignment:
    parcel_id: int
    vehicle_id: int
    points: list[GeoPoint]
    distance_m: float
    round_trip_s: float
    usable_s: float
    why: str


@dataclass(frozen=True, slots=True)
class Unplaced:
    parcel_id: int
    why: str


@dataclass(frozen=True, slots=True)
class Plan:
    assignments: list[Assignment]
    unplaced: list[Unplaced]


def cruise_alt(home: GeoPoint, destination: GeoPoint, cruise_height_m: float) -> float:
    return max(home.alt_amsl, destination.alt_amsl) + cruise_height_m


def route(home: GeoPoint, destination: GeoPoint, cruise_height_m: float) -> list[GeoPoint]:
    """Up over the home pad, across at the cruise altitude, down onto the destination pad."""
    alt = cruise_alt(home, destination, cruise_height_m)
    return [
        home,
        GeoPoint(lat=home.lat, lon=home.lon, alt_amsl=alt),
        GeoPoint(lat=destination.lat, lon=destination.lon, alt_amsl=alt),
        destination,
    ]


def queue_order(parcels: Sequence[QueuedParcel]) -> list[QueuedParcel]:
    return sorted(parcels, key=lambda p: (-p.priority, p.created_at, p.parcel_id))


class _Fleet:
    """The candidates' figures as arrays, for one pass over the queue."""

    def __init__(self, candidates: Sequence[Candidate]) -> None:
        self.candidates = list(candidates)
        col = np.array
        self.lat = col([c.home.lat for c in candidates], dtype=float)
        self.lon = col([c.home.lon for c in candidates], dtype=float)
        self.alt = col([c.home.alt_amsl for c in candidates], dtype=float)
        self.payload = col([c.max_payload_kg for c in candidates], dtype=float)
        self.usable = col([c.usable_s for c in candidates], dtype=float)
        e = [c.envelope for c in candidates]
        self.cruise = col([x.cruise_speed_m_s for x in e], dtype=float)
        self.climb = col([x.climb_speed_m_s for x in e], dtype=float)
        self.descent = col([x.descent_speed_m_s for x in e], dtype=float)
        self.landing = col([x.landing_allowance_s for x in e], dtype=float)
        self.free = np.ones(len(candidates), dtype=bool)

    def round_trips(
        self, destination: GeoPoint, cruise_height_m: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Horizontal distance home → destination and the round-trip time, per candidate."""
        # The azimuthal equidistant projection about the destination gives great-circle
        # distances from it: the same figure as ``distance_m`` from each home.
        north, east = LocalProjection(destination.lat, destination.lon).project_arrays(
            self.lat, self.lon
        )
        distance = np.hypot(north, east)
        alt = np.maximum(self.alt, destination.alt_amsl) + cruise_height_m
        up_home, down_pad = alt - self.alt, alt - destination.alt_amsl
        across = distance / self.cruise
        outbound = up_home / self.climb + across + down_pad / self.descent
        inbound = down_pad / self.climb + across + up_home / self.descent
        return distance, outbound + inbound + 2 * self.landing


def plan(
    parcels: Sequence[QueuedParcel], candidates: Sequence[Candidate], cruise_height_m: float
) -> Plan:
    """One parcel per free vehicle, in queue order; every parcel placed or explained."""
    fleet = _Fleet(candidates)
    assignments: list[Assignment] = []
    unplaced: list[Unplaced] = []
    heaviest = float(fleet.payload.max()) if candidates else 0.0
    for parcel in queue_order(parcels):
        if not candidates:
            unplaced.append(Unplaced(parcel.parcel_id, "no vehicle is available"))
            continue
        if parcel.weight_kg > heaviest:
            unplaced.append(
                Unplaced(
                    parcel.parcel_id,
                    f"{parcel.weight_kg:g} kg is more than any available vehicle carries "
                    f"(at most {heaviest:g} kg)",
                )
            )
            continue
        distance, trip = fleet.round_trips(parcel.destination, cruise_height_m)
        lifts = fleet.payload >= parcel.weight_kg
        reaches = trip <= fleet.usable
        able = lifts & reaches
        if not able.any():
            best = int(np.argmin(np.where(lifts, trip - fleet.usable, np.inf)))
            unplaced.append(
                Unplaced(
                    parcel.parcel_id,
                    f"no vehicle's battery reaches {parcel.pad_name} and back: the best, "
                    f"{fleet.candidates[best].name}, needs {trip[best] / 60:.1f} min and has "
                    f"{fleet.usable[best] / 60:.1f} min with the reserve kept",
                )
            )
            continue
        ready = able & fleet.free
        if not ready.any():
            unplaced.append(
                Unplaced(
                    parcel.parcel_id,
                    f"the {int(able.sum())} vehicle(s) able to fly it are taken by "
                    "parcels ahead of it in the queue",
                )
            )
            continue
        # Nearest first; among equally near homes the one with the most battery to spare.
        order = np.lexsort((-(fleet.usable - trip), np.where(ready, distance, np.inf)))
        chosen = int(order[0])
        fleet.free[chosen] = False
        vehicle = fleet.candidates[chosen]
        points = route(vehicle.home, parcel.destination, cruise_height_m)
        confirmed = estimate(points, vehicle.envelope).round_trip_time_s
        assignments.append(
            Assignment(
                parcel_id=parcel.parcel_id,
                vehicle_id=vehicle.vehicle_id,
                points=points,
                distance_m=float(distance[chosen]),
                round_trip_s=confirmed,
                usable_s=float(fleet.usable[chosen]),
                why=(
                    f"{vehicle.name}: nearest free vehicle of {int(ready.sum())} able "
                    f"({distance[chosen]:.0f} m from its home pad to {parcel.pad_name}; "
                    f"round trip {confirmed / 60:.1f} min of {fleet.usable[chosen] / 60:.1f} min "
                    f"usable; carries {vehicle.max_payload_kg:g} kg)"
                ),
            )
        )
    return Plan(assignments, unplaced)
