"""What the camera can see, in the local NED frame: ground, buildings, decals.

A :class:`Scene` is the renderer's input. :meth:`Scene.from_world` turns a
simulated :class:`~drone_agent.sim.world.World` (its buildings and markers)
into one, with surface textures chosen from a seed; the training-set
generator builds random scenes directly. Heights are NED ``down`` values about
the world origin (the home pad's ground is ``down = 0``; a roof 12 m up is
``down = -12``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drone_agent.sim.camera.designs import MarkerDesign, marker_texture, texture_pyramid
from drone_agent.sim.camera.textures import (
    GROUND_KINDS,
    ROOF_KINDS,
    roof_texture,
    surface_texture,
    wall_texture,
)
from drone_agent.sim.world import World

SKY_BGR = (235, 215, 190)


@dataclass(frozen=True)
class Decal:
    """A flat square texture lying on a horizontal surface (an H pad or a distractor).

    The texture's row 0 edge points along ``heading_rad`` (clockwise from
    north); columns run to the right of it.
    """

    name: str
    north_m: float
    east_m: float
    down_m: float
    heading_rad: float
    size_m: float
    levels: tuple[np.ndarray, ...]  # BGRA mip levels, level 0 the finest
    is_marker: bool = True

    @property
    def up_axis(self) -> np.ndarray:
        return np.array([math.cos(self.heading_rad), math.sin(self.heading_rad), 0.0])

    @property
    def right_axis(self) -> np.ndarray:
        return np.array([-math.sin(self.heading_rad), math.cos(self.heading_rad), 0.0])

    @property
    def center_ned(self) -> np.ndarray:
        return np.array([self.north_m, self.east_m, self.down_m])

    def outline_ned(self, points_per_edge: int = 8) -> np.ndarray:
        """Points along the square's edge, (4 * points_per_edge, 3), corners first of each edge."""
        h = self.size_m / 2
        corners = [(-h, h), (h, h), (h, -h), (-h, -h)]  # (right, up): top-left, clockwise
        pts = []
        for i in range(4):
            (r0, u0), (r1, u1) = corners[i], corners[(i + 1) % 4]
            for f in np.linspace(0.0, 1.0, points_per_edge, endpoint=False):
                r, u = r0 + f * (r1 - r0), u0 + f * (u1 - u0)
                pts.append(self.center_ned + r * self.right_axis + u * self.up_axis)
        return np.array(pts)

    def corners_ned(self) -> np.ndarray:
        """The four corners: top-left, top-right, bottom-right, bottom-left (in the texture)."""
        return self.outline_ned(1)


@dataclass(frozen=True)
class BuildingSurface:
    """A box building: footprint centre, size along/across ``heading_rad``, roof and ground heights."""

    name: str
    north_m: float
    east_m: float
    length_m: float
    width_m: float
    heading_rad: float
    roof_down_m: float
    ground_down_m: float
    roof_levels: tuple[np.ndarray, ...]  # BGR mip levels; columns along the length
    roof_texel_m: float
    wall: np.ndarray  # BGR facade texture, columns along the face, rows downward
    wall_texel_m: float

    @property
    def height_m(self) -> float:
        return self.ground_down_m - self.roof_down_m


@dataclass(frozen=True)
class Scene:
    ground_levels: tuple[np.ndarray, ...]  # BGR mip levels of a tile that repeats
    ground_texel_m: float
    ground_down_m: float = 0.0
    buildings: tuple[BuildingSurface, ...] = ()
    decals: tuple[Decal, ...] = ()
    sky_bgr: tuple[int, int, int] = SKY_BGR
    marker_names: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "marker_names", tuple(d.name for d in self.decals if d.is_marker))

    def decal(self, name: str) -> Decal:
        for d in self.decals:
            if d.name == name:
                return d
        raise KeyError(f"no marker named {name!r}")

    @classmethod
    def from_world(cls, world: World, seed: int = 0, marker_px: int = 1024) -> Scene:
        """The world's geometry with seeded textures; marker designs from their names."""
        rng = np.random.default_rng(seed)
        ground_texel = 0.01
        ground = surface_texture(str(rng.choice(GROUND_KINDS)), rng, 2048, ground_texel)
        buildings = []
        for b in world.buildings:
            roof_texel = 0.01
            tile = surface_texture(str(rng.choice(ROOF_KINDS)), rng, 1024, roof_texel)
            roof = roof_texture(tile, rng, b.length_m, b.width_m, roof_texel)
            height = b.roof_alt_amsl - world.ground_alt_amsl
            buildings.append(
                BuildingSurface(
                    name=b.name,
                    north_m=b.north_m,
                    east_m=b.east_m,
                    length_m=b.length_m,
                    width_m=b.width_m,
                    heading_rad=b.heading_rad,
                    roof_down_m=-height,
                    ground_down_m=0.0,
                    roof_levels=tuple(texture_pyramid(roof, 16)),
                    roof_texel_m=roof_texel,
                    wall=wall_texture(rng, max(b.length_m, b.width_m), height, 0.05),
                    wall_texel_m=0.05,
                )
            )
        decals = [
            Decal(
                name=m.name,
                north_m=m.north_m,
                east_m=m.east_m,
                down_m=world.ground_alt_amsl - m.alt_amsl,
                heading_rad=m.heading_rad,
                size_m=m.size_m,
                levels=tuple(
                    texture_pyramid(marker_texture(MarkerDesign.named(m.design), marker_px), 8)
                ),
            )
            for m in world.markers
        ]
        return cls(
            ground_levels=tuple(texture_pyramid(ground, 64)),
            ground_texel_m=ground_texel,
            buildings=tuple(buildings),
            decals=tuple(decals),
        )
