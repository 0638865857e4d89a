"""Obstacles no map shows, and the forward-looking distance sensor that sees them.

World file (``world.py``)::

    [[obstacles]]
    name = "mast"
    shape = "cylinder"        # or "box"
    lat = ...                 # centre of the footprint
    lon = ...
    radius_m = 1.0            # cylinder
    # length_m, width_m, heading_deg: a box, as a building's footprint
    height_m = 45.0           # from the ground up

    [obstacle_sensor]         # ObstacleSensorConfig
    fov_deg = 60.0

The sensor is a horizontal scanning lidar looking ahead along the body x axis (a LightWare
SF45-like unit, level with the vehicle's centre, ignoring the tilt). It measures the nearest
obstacle or building in each of 72 sectors of 5 degrees across its field of view and reports
them as PX4 expects a proximity sensor to (``OBSTACLE_DISTANCE``, PX4's collision prevention
docs): MAV_FRAME_BODY_FRD, sector 0 centred straight ahead (angle_offset 0, increment 5),
centimetres, ``max_distance + 1`` for a sector in view with nothing in range, UINT16_MAX for
a sector out of view.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from pydantic import BaseModel, ConfigDict, Field
from pymavlink.dialects.v20 import common as mav

if TYPE_CHECKING:
    from drone_agent.sim.vehicle import SimVehicle
    from drone_agent.sim.world import World

SECTORS = 72
SECTOR_DEG = 360.0 / SECTORS
UNKNOWN = 65535  # UINT16_MAX: no reading for this sector


@dataclass(frozen=True)
class Obstacle:
    """A box (footprint ``length_m`` along ``heading_rad`` by ``width_m``) or a cylinder
    (``radius_m``), from ``base_alt_amsl`` up to ``top_alt_amsl``, centred at (north_m,
    east_m) in the world frame."""

    name: str
    shape: Literal["box", "cylinder"]
    north_m: float
    east_m: float
    base_alt_amsl: float
    top_alt_amsl: float
    radius_m: float = 0.0
    length_m: float = 0.0
    width_m: float = 0.0
    heading_rad: float = 0.0

    def spans(self, alt_amsl: float) -> bool:
        return self.base_alt_amsl <= alt_amsl <= self.top_alt_amsl

    def _local(self, north_m: float, east_m: float) -> tuple[float, float]:
        """A world point in the box's frame (along, across its length)."""
        dn, de = north_m - self.north_m, east_m - self.east_m
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        return dn * c + de * s, -dn * s + de * c

    def horizontal_distance_m(self, north_m: float, east_m: float) -> float:
        """From a point to the obstacle's outline (0 inside)."""
        if self.shape == "cylinder":
            return max(
                0.0, math.hypot(north_m - self.north_m, east_m - self.east_m) - self.radius_m
            )
        a, b = self._local(north_m, east_m)
        da, db = max(0.0, abs(a) - self.length_m / 2), max(0.0, abs(b) - self.width_m / 2)
        return math.hypot(da, db)

    def ray_m(self, north_m: float, east_m: float, bearing_rad: float) -> float | None:
        """Distance along a horizontal ray to the outline; None if the ray misses it."""
        dn, de = math.cos(bearing_rad), math.sin(bearing_rad)
        if self.shape == "cylinder":
            pn, pe = north_m - self.north_m, east_m - self.east_m
            along = pn * dn + pe * de
            c = pn * pn + pe * pe - self.radius_m**2
            disc = along * along - c
            if disc < 0:
                return None
            t = -along - math.sqrt(disc)
            if t < 0:
                t = -along + math.sqrt(disc)
            return t if t >= 0 else None
        a, b = self._local(north_m, east_m)
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        da, db = dn * c + de * s, -dn * s + de * c
        t_near, t_far = 0.0, math.inf
        for p, d, half in ((a, da, self.length_m / 2), (b, db, self.width_m / 2)):
            if abs(d) < 1e-12:
                if abs(p) > half:
                    return None
                continue
            t1, t2 = (-half - p) / d, (half - p) / d
            t_near, t_far = max(t_near, min(t1, t2)), min(t_far, max(t1, t2))
            if t_near > t_far:
                return None
        return t_near


class ObstacleSensorConfig(BaseModel):
    """The ``[obstacle_sensor]`` section of a world file."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    enabled: bool = Field(default=True, description="stream OBSTACLE_DISTANCE")
    fov_deg: float = Field(
        default=60.0, ge=SECTOR_DEG, le=360.0, description="field of view, centred ahead"
    )
    min_distance_m: float = Field(default=0.2, ge=0.0, description="closest it can measure")
    max_distance_m: float = Field(default=50.0, gt=0.0, le=650.0, description="its range")
    rays_per_sector: int = Field(
        default=3, ge=1, le=10, description="rays cast across each 5° sector (the nearest counts)"
    )


def obstacle_from_dict(
    data: dict[str, object], projection_at: tuple[float, float], ground: float
) -> Obstacle:
    """One ``[[obstacles]]`` entry, its centre already projected to (north_m, east_m)."""
    shape = str(data.get("shape", "cylinder"))
    if shape not in ("box", "cylinder"):
        raise ValueError(f"obstacle shape {shape!r} is neither box nor cylinder")
    height = float(data["height_m"])  # type: ignore[arg-type]
    if height <= 0:
        raise ValueError("an obstacle's height_m must be positive")
    north, east = projection_at
    common = {
        "name": str(data.get("name", "obstacle")),
        "north_m": north,
        "east_m": east,
        "base_alt_amsl": ground,
        "top_alt_amsl": ground + height,
    }
    if shape == "cylinder":
        radius = float(data["radius_m"])  # type: ignore[arg-type]
        if radius <= 0:
            raise ValueError("a cylinder's radius_m must be positive")
        return Obstacle(shape="cylinder", radius_m=radius, **common)  # type: ignore[arg-type]
    length, width = float(data["length_m"]), float(data["width_m"])  # type: ignore[arg-type]
    if length <= 0 or width <= 0:
        raise ValueError("a box's length_m and width_m must be positive")
    return Obstacle(
        shape="box",
        length_m=length,
        width_m=width,
        heading_rad=math.radians(float(data.get("heading_deg", 0.0))),  # type: ignore[arg-type]
        **common,  # type: ignore[arg-type]
    )


def solids(world: World) -> list[Obstacle]:
    """Everything the sensor can hit: the world's obstacles and its buildings (boxes)."""
    out = list(world.obstacles)
    for b in world.buildings:
        out.append(
            Obstacle(
                name=b.name,
                shape="box",
                north_m=b.north_m,
                east_m=b.east_m,
                base_alt_amsl=world.ground_alt_amsl,
                top_alt_amsl=b.roof_alt_amsl,
                length_m=b.length_m,
                width_m=b.width_m,
                heading_rad=b.heading_rad,
            )
        )
    return out


def scan(
    config: ObstacleSensorConfig,
    things: list[Obstacle],
    north_m: float,
    east_m: float,
    alt_amsl: float,
    yaw_rad: float,
) -> list[int]:
    """The 72 sector distances in centimetres (body frame, sector 0 straight ahead)."""
    level = [o for o in things if o.spans(alt_amsl)]
    max_cm = int(config.max_distance_m * 100)
    half_fov = config.fov_deg / 2
    out = []
    for i in range(SECTORS):
        centre = i * SECTOR_DEG if i * SECTOR_DEG <= 180 else i * SECTOR_DEG - 360
        if abs(centre) > half_fov + 1e-9:
            out.append(UNKNOWN)
            continue
        best = math.inf
        n = config.rays_per_sector
        for k in range(n):
            offset = centre + SECTOR_DEG * ((k + 0.5) / n - 0.5)
            bearing = yaw_rad + math.radians(offset)
            for o in level:
                d = o.ray_m(north_m, east_m, bearing)
                if d is not None:
                    best = min(best, d)
        if best > config.max_distance_m:
            out.append(max_cm + 1)
        else:
            out.append(int(max(best, config.min_distance_m) * 100))
    return out


def obstacle_distance_message(
    config: ObstacleSensorConfig, distances_cm: list[int], time_us: int
) -> mav.MAVLink_message:
    return mav.MAVLink_obstacle_distance_message(
        time_us,
        mav.MAV_DISTANCE_SENSOR_LASER,
        distances_cm,
        int(SECTOR_DEG),
        int(config.min_distance_m * 100),
        int(config.max_distance_m * 100),
        SECTOR_DEG,
        0.0,
        mav.MAV_FRAME_BODY_FRD,
    )


def obstacle_distance(v: SimVehicle) -> mav.MAVLink_message | None:
    """The OBSTACLE_DISTANCE stream (PX4: 10 Hz on an onboard link, 1 Hz on a GCS link)."""
    distances = v.obstacle_scan_cm()
    if distances is None:
        return None
    return obstacle_distance_message(v.setup.obstacle_sensor, distances, int(v.time_s * 1e6))
