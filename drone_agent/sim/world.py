"""The simulated world: flat ground, box buildings with flat roofs, landing markers, and
obstacles no map shows (``obstacles.py``: masts, trees, cranes as cylinders and boxes).

Geometry is given in WGS-84 (what an operator plans routes with) and served in
the local NED frame about the world origin (the home pad), with PX4's local
projection, so the range finder, the renderer and the truth log agree.

World file (TOML or YAML; ``worlds/default.toml``)::

    [origin]            # the home pad; local NED origin
    lat = ...
    lon = ...
    ground_alt_amsl = ...

    [[buildings]]
    name = "handover"
    lat = ...           # centre of the footprint
    lon = ...
    length_m = 12.0     # along heading
    width_m = 8.0
    heading_deg = 30.0  # of the length axis, clockwise from north
    roof_alt_amsl = ...

    [[markers]]
    name = "destination"
    lat = ...
    lon = ...
    heading_deg = 0.0   # direction the H's crossbar runs... see Marker
    size_m = 1.5
    design = "h_square"

    [[obstacles]]       # not in the GCS's map; see obstacles.py
    name = "mast"
    shape = "cylinder"
    lat = ...
    lon = ...
    radius_m = 1.0
    height_m = 45.0

Other sections (``[vehicle]``, ``[wind]``, ``[noise]``, ``[camera]``...) belong
to the simulator's settings and are ignored here.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from drone_agent.sim.obstacles import Obstacle, obstacle_from_dict
from skydrop_contracts.geo import GeoPoint, LocalProjection

DEFAULT_WORLD_PATH = Path(__file__).with_name("worlds") / "default.toml"


@dataclass(frozen=True)
class Building:
    """A box with a flat roof; footprint centred at (north_m, east_m) in the world frame."""

    name: str
    north_m: float
    east_m: float
    length_m: float
    width_m: float
    heading_rad: float
    roof_alt_amsl: float

    def corners(self) -> list[tuple[float, float]]:
        """The footprint's corners (north_m, east_m), in order around it."""
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        half_l, half_w = self.length_m / 2, self.width_m / 2
        return [
            (self.north_m + a * c - b * s, self.east_m + a * s + b * c)
            for a, b in ((half_l, half_w), (half_l, -half_w), (-half_l, -half_w), (-half_l, half_w))
        ]

    def contains(self, north_m: float, east_m: float) -> bool:
        dn, de = north_m - self.north_m, east_m - self.east_m
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        along = dn * c + de * s
        across = -dn * s + de * c
        return abs(along) <= self.length_m / 2 and abs(across) <= self.width_m / 2


@dataclass(frozen=True)
class Marker:
    """A square landing pad lying flat on the surface under its centre.

    ``heading_rad`` is the direction (clockwise from north) of the pad's "up"
    axis: the direction the H's two uprights run.
    """

    name: str
    north_m: float
    east_m: float
    alt_amsl: float
    heading_rad: float
    size_m: float = 1.5
    design: str = "h_square"


@dataclass(frozen=True)
class World:
    origin: GeoPoint  # the home pad, on the ground
    buildings: tuple[Building, ...] = ()
    markers: tuple[Marker, ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    projection: LocalProjection = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "projection", LocalProjection.at(self.origin))

    @property
    def ground_alt_amsl(self) -> float:
        return self.origin.alt_amsl

    def surface_alt_amsl(self, north_m: float, east_m: float) -> float:
        """Altitude of whatever is under a point: the highest roof there, or the ground."""
        alt = self.ground_alt_amsl
        for b in self.buildings:
            if b.roof_alt_amsl > alt and b.contains(north_m, east_m):
                alt = b.roof_alt_amsl
        return alt

    def marker(self, name: str) -> Marker:
        for m in self.markers:
            if m.name == name:
                return m
        raise KeyError(f"no marker named {name!r}")

    def marker_geo(self, name: str) -> GeoPoint:
        m = self.marker(name)
        lat, lon = self.projection.reproject(m.north_m, m.east_m)
        return GeoPoint(lat=lat, lon=lon, alt_amsl=m.alt_amsl)

    # ----------------------------------------------------------------- loading

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> World:
        try:
            o = data["origin"]
            origin = GeoPoint(
                lat=float(o["lat"]), lon=float(o["lon"]), alt_amsl=float(o["ground_alt_amsl"])
            )
            proj = LocalProjection.at(origin)
            buildings: list[Building] = []
            for b in data.get("buildings", []) or []:
                n, e = proj.project(float(b["lat"]), float(b["lon"]))
                buildings.append(
                    Building(
                        name=str(b.get("name", f"building{len(buildings)}")),
                        north_m=n,
                        east_m=e,
                        length_m=float(b["length_m"]),
                        width_m=float(b["width_m"]),
                        heading_rad=math.radians(float(b.get("heading_deg", 0.0))),
                        roof_alt_amsl=float(b["roof_alt_amsl"]),
                    )
                )
            world = cls(origin=origin, buildings=tuple(buildings))
            markers: list[Marker] = []
            for m in data.get("markers", []) or []:
                n, e = proj.project(float(m["lat"]), float(m["lon"]))
                markers.append(
                    Marker(
                        name=str(m.get("name", f"marker{len(markers)}")),
                        north_m=n,
                        east_m=e,
                        alt_amsl=world.surface_alt_amsl(n, e),
                        heading_rad=math.radians(float(m.get("heading_deg", 0.0))),
                        size_m=float(m.get("size_m", 1.5)),
                        design=str(m.get("design", "h_square")),
                    )
                )
            obstacles = [
                obstacle_from_dict(
                    o, proj.project(float(o["lat"]), float(o["lon"])), origin.alt_amsl
                )
                for o in data.get("obstacles", []) or []
            ]
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"invalid world: {exc}") from exc
        return cls(
            origin=origin,
            buildings=tuple(buildings),
            markers=tuple(markers),
            obstacles=tuple(obstacles),
        )

    @classmethod
    def load(cls, path: str | Path = DEFAULT_WORLD_PATH) -> World:
        return cls.from_dict(load_world_file(path))


def load_world_file(path: str | Path) -> dict[str, Any]:
    """Read a TOML or YAML world file into a mapping."""
    path = Path(path)
    text = path.read_text()
    data = yaml.safe_load(text) if path.suffix in (".yaml", ".yml") else tomllib.loads(text)
    if not isinstance(data, dict):
        raise ValueError(f"invalid world file {path}: not a mapping")
    return data
