"""Labelled frames rendered by the simulator's camera, for training and evaluation.

Every sample is a fresh random scene: a ground texture, sometimes a building
(roof, parapet, walls), one to three H pads of random designs (the positive
class: bare H, H in a square, circle or polygon, light on dark and dark on
light, with and without borders and decorations; a bare H in the polarity
that stands out from the surface it is painted on), marker-like distractors
(rings, crosses, T, X, letters and digits, an H without its crossbar,
ladders, solar panels, boxes), seen from 0.6–18 m at tilts up to 25° with the
pad anywhere in the image, then degraded: vibration blur, brightness changes,
sensor noise and JPEG artefacts. Sample ``i`` of a seed is always the same.

Splits draw their textures, designs and poses from disjoint seed streams
(``train`` and ``eval``), so the held-out set never shares a texture with
the training set. These are renders, not photographs: see MODEL.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np

from drone_agent.sim.camera.designs import (
    CONFUSABLE_KINDS,
    CONFUSABLE_LETTERS,
    DISTRACTOR_KINDS,
    MarkerDesign,
    distractor_texture,
    marker_texture,
    mean_luminance,
    texture_pyramid,
)
from drone_agent.sim.camera.effects import CameraEffects, EffectsPipeline
from drone_agent.sim.camera.renderer import CameraRenderer
from drone_agent.sim.camera.scene import BuildingSurface, Decal, Scene
from drone_agent.sim.camera.textures import (
    GROUND_KINDS,
    ROOF_KINDS,
    roof_texture,
    surface_texture,
    wall_texture,
)
from drone_agent.vision.fisheye import CameraCalibration, rotation_from_rpy

Split = Literal["train", "eval"]
#: Bumped whenever sample ``i`` of a seed renders differently, so that no cache of frames or
#: crops made before is read as the new ones (2: a bare H painted to contrast with its surface).
RENDER_VERSION = 2
_SPLIT_SEED = {"train": 1_000, "eval": 9_000_000}


@dataclass(frozen=True)
class Sample:
    """A frame and its pads: boxes (K, 4) as x0, y0, x1, y1 and centres (K, 2), pixels."""

    image: np.ndarray
    boxes: np.ndarray
    centers: np.ndarray
    heights_m: np.ndarray  # lens height above each pad
    ignore: np.ndarray  # (J, 4) boxes of pads cut by the image border with their centre outside: neither hit nor miss
    distractors: int = 0


@dataclass(frozen=True)
class _Paint:
    """A decal's texture; for a bare H also the other polarity, painted where this one would
    blend into the surface (:meth:`MarkerDesign.blends_into`), as an operator paints it."""

    levels: tuple[np.ndarray, ...]
    design: MarkerDesign = MarkerDesign()  # only read with ``inverted``
    inverted: tuple[np.ndarray, ...] | None = None

    def on(self, surface_luminance: float) -> tuple[np.ndarray, ...]:
        """The texture painted on a surface of this mean luminance."""
        if self.inverted is not None and self.design.blends_into(surface_luminance):
            return self.inverted
        return self.levels

    @classmethod
    def of_pad(cls, design: MarkerDesign) -> _Paint:
        def levels(d: MarkerDesign) -> tuple[np.ndarray, ...]:
            return tuple(texture_pyramid(marker_texture(d, 512), 8))

        inverted = levels(design.inverted()) if design.shape == "none" else None
        return cls(levels(design), design, inverted)

    @classmethod
    def of_texture(cls, texture: np.ndarray) -> _Paint:
        """A distractor: one texture, whatever the surface."""
        return cls(tuple(texture_pyramid(texture, 8)))


@dataclass
class _Pools:
    ground: list[tuple[np.ndarray, ...]] = field(default_factory=list)
    ground_texel_m: list[float] = field(default_factory=list)
    roof_tiles: list[np.ndarray] = field(default_factory=list)
    walls: list[np.ndarray] = field(default_factory=list)
    pads: list[_Paint] = field(default_factory=list)
    distractors: list[_Paint] = field(default_factory=list)
    effects: list[EffectsPipeline] = field(default_factory=list)


class SceneSampler:
    """Draws random scenes and renders labelled frames of them."""

    def __init__(
        self,
        calibration: CameraCalibration,
        seed: int = 0,
        split: Split = "train",
        pool_size: int = 24,
        height_range_m: tuple[float, float] = (0.6, 18.0),
        marker_probability: float = 0.85,
        confusables: int = 0,
    ) -> None:
        """``confusables``: that many more distractor textures of the kinds most like an H
        (letters M N U W, ladders, bars, crosses), for a second stage that must tell them
        apart; 0 leaves the samples exactly as they were."""
        self.calibration = calibration
        self.seed = seed
        self.split = split
        self.height_range_m = height_range_m
        self.marker_probability = marker_probability
        self._base = _SPLIT_SEED[split] + 7919 * seed
        self._pools = self._make_pools(pool_size)
        rng = np.random.default_rng([self._base, 3])  # its own stream: the pools above stay put
        for _ in range(confusables):
            kind = str(rng.choice(CONFUSABLE_KINDS))
            texture = distractor_texture(kind, rng, 256, letters=CONFUSABLE_LETTERS)
            self._pools.distractors.append(_Paint.of_texture(texture))
        empty = Scene(
            ground_levels=self._pools.ground[0], ground_texel_m=self._pools.ground_texel_m[0]
        )
        self.renderer = CameraRenderer(calibration, empty, effects=CameraEffects.none(), seed=seed)

    def _make_pools(self, n: int) -> _Pools:
        rng = np.random.default_rng([self._base, 1])
        p = _Pools()
        for _ in range(n):
            texel = float(rng.uniform(0.008, 0.025))
            p.ground.append(
                tuple(
                    texture_pyramid(
                        surface_texture(str(rng.choice(GROUND_KINDS)), rng, 1024, texel), 32
                    )
                )
            )
            p.ground_texel_m.append(texel)
            p.roof_tiles.append(surface_texture(str(rng.choice(ROOF_KINDS)), rng, 512, 0.01))
            p.walls.append(wall_texture(rng, 30.0, 20.0, 0.05))
        for _ in range(n * 8):
            p.pads.append(_Paint.of_pad(MarkerDesign.random(rng)))
        for _ in range(n * 6):
            kind = str(rng.choice(DISTRACTOR_KINDS))
            p.distractors.append(_Paint.of_texture(distractor_texture(kind, rng, 256)))
        for _ in range(8):
            fx = CameraEffects(
                motion_blur_px=float(rng.choice([0.0, 0.8, 2.0, 4.0])),
                brightness=float(rng.uniform(0.55, 1.5)),
                brightness_variation=0.25,
                noise_std=float(rng.uniform(0.0, 7.0)),
                jpeg_quality=int(rng.integers(40, 96)) if rng.random() < 0.7 else None,
            )
            p.effects.append(
                EffectsPipeline(
                    fx,
                    self.calibration.model.width,
                    self.calibration.model.height,
                    int(rng.integers(1 << 30)),
                )
            )
        return p

    # ----------------------------------------------------------------- one sample

    def sample(
        self, index: int, with_marker: bool | None = None, height_m: float | None = None
    ) -> Sample:
        rng = np.random.default_rng([self._base, 2, index])
        if with_marker is None:
            with_marker = bool(rng.random() < self.marker_probability)
        lo, hi = self.height_range_m
        h = (
            height_m
            if height_m is not None
            else float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        )
        p = self._pools
        g = int(rng.integers(len(p.ground)))
        building = self._building(rng) if rng.random() < 0.6 else None
        surface_down = building.roof_down_m if building is not None else 0.0
        # The lens pose: tilt up to 25°, any heading; the first pad somewhere in view.
        roll, pitch = (
            float(np.clip(rng.normal(0, math.radians(9)), -math.radians(25), math.radians(25)))
            for _ in range(2)
        )
        R = rotation_from_rpy(roll, pitch, float(rng.uniform(-math.pi, math.pi)))  # noqa: N806
        anchor_ne = (
            np.array([0.0, 0.0])
            if building is None
            else np.array([building.north_m, building.east_m]) + rng.uniform(-3, 3, 2)
        )
        pos = self._pose_looking_at(rng, anchor_ne, surface_down, h, R)
        ground = mean_luminance(p.ground[g][-1])
        decals: list[Decal] = []
        if with_marker:
            decals.append(
                self._decal(
                    rng,
                    "pad0",
                    p.pads,
                    anchor_ne,
                    building,
                    ground,
                    float(rng.uniform(1.2, 1.8)),
                    True,
                )
            )
            for k in range(int(rng.choice([0, 0, 0, 1, 2]))):
                ne = anchor_ne + rng.uniform(-1.2, 1.2, 2) * max(h, 2.0)
                decals.append(
                    self._decal(
                        rng,
                        f"pad{k + 1}",
                        p.pads,
                        ne,
                        building,
                        ground,
                        float(rng.uniform(1.0, 2.0)),
                        True,
                    )
                )
        for k in range(int(rng.integers(0, 7))):
            ne = anchor_ne + rng.uniform(-1.3, 1.3, 2) * max(h, 2.0)
            decals.append(
                self._decal(
                    rng,
                    f"clutter{k}",
                    p.distractors,
                    ne,
                    building,
                    ground,
                    float(rng.uniform(0.3, 2.5)),
                    False,
                )
            )
        decals = _without_overlaps(decals)
        scene = Scene(
            ground_levels=p.ground[g],
            ground_texel_m=p.ground_texel_m[g],
            buildings=(building,) if building is not None else (),
            decals=tuple(decals),
        )
        self.renderer.set_scene(scene)
        image = self.renderer.render(pos, R)
        image = p.effects[int(rng.integers(len(p.effects)))].apply(image, float(rng.uniform(0, 60)))
        boxes, centers, heights, ignore = [], [], [], []
        cam, _ = self.renderer.camera_pose(pos, R)
        for d in decals:
            if not d.is_marker:
                continue
            proj = self.renderer.project_marker(d.name, pos, R)
            if proj.bbox_px is None:
                continue
            x0, y0, x1, y1 = proj.bbox_px
            if proj.visible and proj.center_px is not None and (x1 - x0) >= 6 and (y1 - y0) >= 6:
                boxes.append(proj.bbox_px)
                centers.append(proj.center_px)
                heights.append(d.down_m - cam[2])
            else:
                ignore.append(proj.bbox_px)
        return Sample(
            image=image,
            boxes=np.array(boxes, np.float32).reshape(-1, 4),
            centers=np.array(centers, np.float32).reshape(-1, 2),
            heights_m=np.array(heights, np.float32),
            ignore=np.array(ignore, np.float32).reshape(-1, 4),
            distractors=sum(not d.is_marker for d in decals),
        )

    def _pose_looking_at(
        self,
        rng: np.random.Generator,
        target_ne: np.ndarray,
        surface_down: float,
        h: float,
        R: np.ndarray,
    ) -> np.ndarray:  # noqa: N803
        """A vehicle position ``h`` above the surface whose lens sees ``target_ne`` at a random pixel."""
        model = self.calibration.model
        margin = 0.08
        col = rng.uniform(margin, 1 - margin) * model.width
        row = rng.uniform(margin, 1 - margin) * model.height
        ray_cam = model.pixel_to_ray(np.array(col), np.array(row))
        R_nc = R @ self.calibration.mount.R_body_cam  # noqa: N806
        d = R_nc @ ray_cam
        if d[2] < 0.2:  # looking too flat: look straight down instead
            d = R_nc @ np.array([0.0, 0.0, 1.0])
        t = h / d[2]
        lens = np.array([target_ne[0], target_ne[1], surface_down]) - t * d
        return lens - R @ np.array(self.calibration.mount.position_body_m)

    def _building(self, rng: np.random.Generator) -> BuildingSurface:
        p = self._pools
        length, width = float(rng.uniform(8, 30)), float(rng.uniform(6, 20))
        height = float(rng.uniform(3, 20))
        roof = roof_texture(
            p.roof_tiles[int(rng.integers(len(p.roof_tiles)))], rng, length, width, 0.02
        )
        return BuildingSurface(
            name="b",
            north_m=float(rng.uniform(-4, 4)),
            east_m=float(rng.uniform(-4, 4)),
            length_m=length,
            width_m=width,
            heading_rad=float(rng.uniform(0, math.pi)),
            roof_down_m=-height,
            ground_down_m=0.0,
            roof_levels=tuple(texture_pyramid(roof, 16)),
            roof_texel_m=0.02,
            wall=p.walls[int(rng.integers(len(p.walls)))],
            wall_texel_m=0.05,
        )

    @staticmethod
    def _decal(
        rng: np.random.Generator,
        name: str,
        pool: list[_Paint],
        ne: np.ndarray,
        building: BuildingSurface | None,
        ground_luminance: float,
        size_m: float,
        is_marker: bool,
    ) -> Decal:
        on_roof = building is not None and _inside(building, ne, margin=size_m * 0.75)
        if building is not None and not on_roof and _inside(building, ne, margin=-size_m - 1.0):
            ne = np.array(
                [building.north_m, building.east_m]
            )  # straddling the parapet: move it on the roof
            on_roof = True
        down = building.roof_down_m if (building is not None and on_roof) else 0.0
        surface = (
            mean_luminance(building.roof_levels[-1])
            if building is not None and on_roof
            else ground_luminance
        )
        return Decal(
            name=name,
            north_m=float(ne[0]),
            east_m=float(ne[1]),
            down_m=down,
            heading_rad=float(rng.uniform(-math.pi, math.pi)),
            size_m=size_m,
            levels=pool[int(rng.integers(len(pool)))].on(surface),
            is_marker=is_marker,
        )


def _inside(b: BuildingSurface, ne: np.ndarray, margin: float) -> bool:
    dn, de = float(ne[0]) - b.north_m, float(ne[1]) - b.east_m
    c, s = math.cos(b.heading_rad), math.sin(b.heading_rad)
    along, across = dn * c + de * s, -dn * s + de * c
    return abs(along) <= b.length_m / 2 - margin and abs(across) <= b.width_m / 2 - margin


def _without_overlaps(decals: list[Decal]) -> list[Decal]:
    """Drop decals that would overlap one kept before them (pads first)."""
    kept: list[Decal] = []
    for d in decals:
        if all(
            math.hypot(d.north_m - k.north_m, d.east_m - k.east_m) > 0.75 * (d.size_m + k.size_m)
            or d.down_m != k.down_m
            for k in kept
        ):
            kept.append(d)
    return kept


def resize_for_net(image: np.ndarray, size: int = 300) -> np.ndarray:
    """The network's view of a frame: squashed to ``size`` × ``size`` (as SSD does)."""
    return cv2.resize(image, (size, size), interpolation=cv2.INTER_AREA)


def seed_list(text: str) -> list[int]:
    """``0,2,4`` -> [0, 2, 4] (argparse reports the ValueError as an invalid value)."""
    seeds = [int(v) for v in text.split(",")]
    if any(v < 0 for v in seeds) or len(set(seeds)) != len(seeds):
        raise ValueError(text)
    return seeds


def number_list(text: str) -> tuple[float, ...]:
    """``0.85,0.9,1`` -> (0.85, 0.9, 1.0) (argparse reports the ValueError as an invalid value)."""
    return tuple(float(v) for v in text.split(","))
