"""What a proximity sensor's OBSTACLE_DISTANCE says is around the vehicle.

The message (MAVLink common; PX4's collision prevention reads the same): ``distances`` in
centimetres for up to 72 sectors of ``increment_f`` degrees (``increment`` when 0), sector 0
at ``angle_offset`` from the frame's reference: the vehicle's nose for MAV_FRAME_BODY_FRD,
north for MAV_FRAME_GLOBAL / MAV_FRAME_LOCAL_NED. UINT16_MAX is "no reading", anything
above ``max_distance`` "nothing in range", below ``min_distance`` "closer than it can tell"
(read as the minimum). The adapter reads it with MAVSDK's mavlink_direct.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

UNKNOWN_CM = 65535
MAV_FRAME_GLOBAL = 0
MAV_FRAME_LOCAL_NED = 1
MAV_FRAME_BODY_FRD = 12


@dataclass(frozen=True, slots=True)
class Sighting:
    distance_m: float
    bearing_rad: float  # from north, clockwise


@dataclass(frozen=True, slots=True)
class ObstacleScan:
    """One OBSTACLE_DISTANCE: sector distances (None: no reading or nothing in range)."""

    distances_m: tuple[float | None, ...]
    increment_deg: float
    angle_offset_deg: float
    north_aligned: bool
    max_distance_m: float
    received_s: float  # the agent's monotonic clock

    @classmethod
    def parse(cls, fields_json: str, received_s: float) -> ObstacleScan | None:
        """None for a message that says nothing usable (no sector width, unknown frame)."""
        try:
            f = json.loads(fields_json)
            raw = [int(d) for d in f["distances"]]
            increment = float(f.get("increment_f") or 0.0) or float(f["increment"])
            frame = int(f.get("frame", MAV_FRAME_GLOBAL))
            min_cm, max_cm = int(f["min_distance"]), int(f["max_distance"])
            offset = float(f.get("angle_offset", 0.0))
        except (ValueError, KeyError, TypeError):
            return None
        if increment <= 0 or frame not in (
            MAV_FRAME_GLOBAL,
            MAV_FRAME_LOCAL_NED,
            MAV_FRAME_BODY_FRD,
        ):
            return None
        distances = tuple(
            None if d == UNKNOWN_CM or d > max_cm else max(d, min_cm) / 100.0 for d in raw
        )
        return cls(
            distances_m=distances,
            increment_deg=increment,
            angle_offset_deg=offset,
            north_aligned=frame != MAV_FRAME_BODY_FRD,
            max_distance_m=max_cm / 100.0,
            received_s=received_s,
        )

    def sightings(self, heading_rad: float) -> list[Sighting]:
        """Every sector with something in range, its bearing from north."""
        out = []
        for i, d in enumerate(self.distances_m):
            if d is None:
                continue
            angle = math.radians(self.angle_offset_deg + i * self.increment_deg)
            bearing = angle if self.north_aligned else heading_rad + angle
            out.append(Sighting(d, bearing % (2 * math.pi)))
        return out

    def nearest_in_corridor(
        self, heading_rad: float, course_rad: float, half_width_m: float
    ) -> Sighting | None:
        """The closest sighting ahead along ``course_rad`` less than ``half_width_m`` aside."""
        best: Sighting | None = None
        for s in self.sightings(heading_rad):
            off = (s.bearing_rad - course_rad + math.pi) % (2 * math.pi) - math.pi
            ahead = abs(off) < math.pi / 2
            aside = s.distance_m * abs(math.sin(off))
            if ahead and aside < half_width_m and (best is None or s.distance_m < best.distance_m):
                best = s
        return best
