"""The simulator's downward fisheye camera: renders a :class:`Scene` from a true pose.

API (what the simulator and the vision code call)::

    renderer = CameraRenderer(calibration, world_or_scene, effects=CameraEffects(), seed=0)
    image = renderer.render(position_ned_m, R_ned_body, t_s)   # (720, 900, 3) BGR uint8
    proj = renderer.project_marker("destination", position_ned_m, R_ned_body)
    proj.center_px, proj.corners_px, proj.bbox_px, proj.visible

``position_ned_m`` is the vehicle's centre of mass in the world's local NED
frame (metres about the world origin; ground at ``down = 0``), ``R_ned_body``
rotates FRD body vectors into NED. The camera mount (lens offset and rotation)
comes from the calibration, so callers pass the vehicle pose. Pass the
simulator's "true" calibration here (see ``projection.perturbed_calibration``) and
give the agent the nominal one to model calibration error.

How it is fast: every pixel's camera ray is computed once. A plane (ground,
roof, wall, pad) maps rays to its texture by a 3 × 3 homography, so a frame is
a few ``cv2.transform`` + ``cv2.remap`` passes. Ground, roofs and walls are
sampled at half resolution from maps computed at quarter resolution (they are
smooth) and upscaled; pads and distractors are drawn at full resolution, only
inside their image bounding box, from mip levels matched to their distance.
Ground decals are not hidden by buildings (keep them clear of walls).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from drone_agent.sim.camera.effects import CameraEffects, EffectsPipeline
from drone_agent.sim.camera.projection import MarkerProjection, plane_homography
from drone_agent.sim.camera.scene import BuildingSurface, Decal, Scene
from drone_agent.sim.world import World
from drone_agent.vision.fisheye import CameraCalibration, FisheyeModel

_DOWN = np.array([0.0, 0.0, 1.0])
_GUTTER = 2


def _compare(src: np.ndarray, value: float, cmpop: int) -> np.ndarray:
    """``cv2.compare`` against a scalar: OpenCV takes one, its type stubs list only arrays."""
    return cv2.compare(src, value, cmpop)  # type: ignore[call-overload]


def _rays_at(model: FisheyeModel, factor: int) -> np.ndarray:
    """Rays at the pixel centres of the image downsampled by ``factor`` (OpenCV's centre convention)."""
    h, w = model.height // factor, model.width // factor
    rows, cols = np.mgrid[0:h, 0:w].astype(np.float64)
    return model.pixel_to_ray((cols + 0.5) * factor - 0.5, (rows + 0.5) * factor - 0.5).astype(
        np.float32
    )


class _Atlas:
    """Roof and wall textures of every building packed into one image, with gutters."""

    def __init__(self, buildings: tuple[BuildingSurface, ...], level: int) -> None:
        tiles: list[np.ndarray] = []
        for b in buildings:
            tiles.append(b.roof_levels[min(level, len(b.roof_levels) - 1)])
            tiles.append(b.wall)
        padded = [
            cv2.copyMakeBorder(t, _GUTTER, _GUTTER, _GUTTER, _GUTTER, cv2.BORDER_REPLICATE)
            for t in tiles
        ]
        width = max(p.shape[1] for p in padded)
        height = sum(p.shape[0] for p in padded)
        self.image = np.zeros((height, width, 3), np.uint8)
        self.offsets: list[tuple[int, int, int, int]] = []  # x0, y0, w, h of each tile's interior
        y = 0
        for t, p in zip(tiles, padded, strict=True):
            self.image[y : y + p.shape[0], : p.shape[1]] = p
            self.offsets.append((_GUTTER, y + _GUTTER, t.shape[1], t.shape[0]))
            y += p.shape[0]


class CameraRenderer:
    """Renders frames of one fisheye camera looking at one scene."""

    def __init__(
        self,
        calibration: CameraCalibration,
        world: World | Scene,
        effects: CameraEffects | None = None,
        seed: int = 0,
    ) -> None:
        self.calibration = calibration
        self.model = calibration.model
        self.scene = world if isinstance(world, Scene) else Scene.from_world(world, seed)
        self.width, self.height = self.model.width, self.model.height
        self._seed = seed
        self._R_body_cam = calibration.mount.R_body_cam
        self._mount_pos = np.array(calibration.mount.position_body_m, np.float64)
        self._rays_full = self.model.pixel_grid_rays().astype(np.float32)
        self._rays_quarter = _rays_at(self.model, 4)
        self._half_size = (self.width // 2, self.height // 2)
        self._focal_px = abs(self.model.poly[0])
        self._atlases: dict[int, _Atlas] = {}
        self._sky_half = np.full(
            (self._half_size[1], self._half_size[0], 3), self.scene.sky_bgr, np.uint8
        )
        self.effects = effects if effects is not None else CameraEffects()
        self._pipeline = EffectsPipeline(self.effects, self.width, self.height, seed)

    def set_scene(self, scene: Scene) -> None:
        """Look at another scene (keeps the precomputed rays; the training-set generator swaps scenes)."""
        self.scene = scene
        self._atlases = {}
        self._sky_half = np.full(
            (self._half_size[1], self._half_size[0], 3), scene.sky_bgr, np.uint8
        )

    def set_effects(self, effects: CameraEffects) -> None:
        """Change the degradations (keeps the scene and the precomputed rays)."""
        self.effects = effects
        self._pipeline = EffectsPipeline(effects, self.width, self.height, self._seed)

    # ----------------------------------------------------------------- pose

    def camera_pose(
        self, position_ned_m: np.ndarray, R_ned_body: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:  # noqa: N803
        """Lens position in NED and ``R_ned_cam`` for a vehicle pose."""
        R_nb = np.asarray(R_ned_body, np.float64)  # noqa: N806
        return np.asarray(
            position_ned_m, np.float64
        ) + R_nb @ self._mount_pos, R_nb @ self._R_body_cam

    def project_points(
        self, points_ned: np.ndarray, position_ned_m: np.ndarray, R_ned_body: np.ndarray
    ) -> np.ndarray:  # noqa: N803
        """NED points (N, 3) to pixels (N, 2) as (col, row); NaN where unseen."""
        cam, R_nc = self.camera_pose(position_ned_m, R_ned_body)  # noqa: N806
        rays = (np.asarray(points_ned, np.float64) - cam) @ R_nc  # rows: R_nc.T @ (p - cam)
        return self.model.ray_to_pixel(rays)

    def project_marker(
        self, name: str, position_ned_m: np.ndarray, R_ned_body: np.ndarray
    ) -> MarkerProjection:  # noqa: N803
        decal = self.scene.decal(name)
        return self._project_decal(decal, position_ned_m, R_ned_body)

    def _project_decal(
        self, decal: Decal, position_ned_m: np.ndarray, R_ned_body: np.ndarray
    ) -> MarkerProjection:  # noqa: N803
        cam, _ = self.camera_pose(position_ned_m, R_ned_body)
        pts = np.vstack([decal.center_ned[None, :], decal.corners_ned(), decal.outline_ned(16)])
        px = self.project_points(pts, position_ned_m, R_ned_body)
        center = px[0] if np.all(np.isfinite(px[0])) else None
        outline = px[5:]
        finite = outline[np.all(np.isfinite(outline), axis=1)]
        bbox = None
        if len(finite):
            x0, y0 = np.clip(finite.min(axis=0), 0, [self.width - 1, self.height - 1])
            x1, y1 = np.clip(finite.max(axis=0), 0, [self.width - 1, self.height - 1])
            if x1 > x0 and y1 > y0:
                bbox = (float(x0), float(y0), float(x1), float(y1))
        in_front = cam[2] < decal.down_m
        visible = bool(
            in_front
            and center is not None
            and 0 <= center[0] <= self.width - 1
            and 0 <= center[1] <= self.height - 1
        )
        return MarkerProjection(
            center_px=center,
            corners_px=px[1:5],
            bbox_px=bbox,
            visible=visible,
            distance_m=float(np.linalg.norm(decal.center_ned - cam)),
        )

    # ----------------------------------------------------------------- rendering

    def render(
        self, position_ned_m: np.ndarray, R_ned_body: np.ndarray, t_s: float = 0.0
    ) -> np.ndarray:  # noqa: N803
        """One frame, (height, width, 3) BGR uint8, with the configured effects."""
        cam, R_nc = self.camera_pose(position_ned_m, R_ned_body)  # noqa: N806
        half = self._render_background(cam, R_nc)
        image = cv2.resize(half, (self.width, self.height), interpolation=cv2.INTER_LINEAR)
        for decal in self.scene.decals:
            self._draw_decal(image, decal, cam, R_nc, position_ned_m, R_ned_body)
        return self._pipeline.apply(image, t_s)

    def _quarter_maps(self, hom: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Texture (col, row) and ``w`` of every quarter-resolution pixel through a homography."""
        x, y, w = cv2.split(cv2.transform(self._rays_quarter, hom.astype(np.float32)))
        return cv2.divide(x, w), cv2.divide(y, w), w

    def _to_half(self, image: np.ndarray) -> np.ndarray:
        return cv2.resize(image, self._half_size, interpolation=cv2.INTER_LINEAR)

    def _half_mask(self, quarter_mask: np.ndarray) -> np.ndarray:
        """Upsample a 0/255 mask with a smooth edge, as if the coordinates had been interpolated."""
        return _compare(self._to_half(quarter_mask), 127, cv2.CMP_GT)

    def _ground_level(self, height_m: float, texel_m: float, n_levels: int) -> int:
        footprint = 2.0 * max(height_m, 0.05) / self._focal_px  # metres per half-res pixel at nadir
        return int(np.clip(math.floor(math.log2(max(footprint / texel_m, 1.0))), 0, n_levels - 1))

    def _render_background(self, cam: np.ndarray, R_nc: np.ndarray) -> np.ndarray:  # noqa: N803
        s = self.scene
        level = self._ground_level(s.ground_down_m - cam[2], s.ground_texel_m, len(s.ground_levels))
        tex = s.ground_levels[level]
        texel = s.ground_texel_m * (s.ground_levels[0].shape[1] / tex.shape[1])
        period = texel * tex.shape[1]
        origin = np.array(
            [
                math.floor(cam[0] / period) * period,
                math.floor(cam[1] / period) * period,
                s.ground_down_m,
            ]
        )
        hom = plane_homography(
            cam, R_nc, origin, np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]), texel
        )
        if hom is None or cam[2] >= s.ground_down_m:
            return self._sky_half.copy()
        mx, my, w = self._quarter_maps(hom)
        canvas = cv2.remap(
            tex, self._to_half(mx), self._to_half(my), cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP
        )
        self._draw_buildings(canvas, cam, R_nc)
        sky = _compare(w, 0.0, cv2.CMP_LE)
        if cv2.countNonZero(sky):
            cv2.copyTo(self._sky_half, self._half_mask(sky), canvas)
        return canvas

    def _draw_buildings(self, canvas: np.ndarray, cam: np.ndarray, R_nc: np.ndarray) -> None:  # noqa: N803
        if not self.scene.buildings:
            return
        lowest_roof = min(b.roof_down_m for b in self.scene.buildings)
        roof_b = self.scene.buildings[0]
        level = self._ground_level(
            lowest_roof - cam[2], roof_b.roof_texel_m, len(roof_b.roof_levels)
        )
        atlas = self._atlases.get(level)
        if atlas is None:
            atlas = self._atlases[level] = _Atlas(self.scene.buildings, level)
        sx = np.full((self._half_size[1], self._half_size[0]), -100.0, np.float32)
        sy = sx.copy()
        drawn = False
        for i, b in enumerate(self.scene.buildings):
            roof_x0, roof_y0, roof_w, roof_h = atlas.offsets[2 * i]
            wall_x0, wall_y0, wall_w, wall_h = atlas.offsets[2 * i + 1]
            along = np.array([math.cos(b.heading_rad), math.sin(b.heading_rad), 0.0])
            across = np.array([-math.sin(b.heading_rad), math.cos(b.heading_rad), 0.0])
            centre = np.array([b.north_m, b.east_m, b.roof_down_m])
            layers: list[
                tuple[
                    np.ndarray,
                    np.ndarray,
                    np.ndarray,
                    float,
                    tuple[float, float],
                    tuple[float, float],
                ]
            ] = []
            # Walls facing the lens: origin at the face's top-left corner seen from outside.
            for normal, axis, half_out, half_len, face_len in (
                (along, across, b.length_m / 2, b.width_m / 2, b.width_m),
                (-along, -across, b.length_m / 2, b.width_m / 2, b.width_m),
                (across, -along, b.width_m / 2, b.length_m / 2, b.length_m),
                (-across, along, b.width_m / 2, b.length_m / 2, b.length_m),
            ):
                face_centre = centre + half_out * normal
                if normal @ (cam - face_centre) <= 0:
                    continue
                origin = face_centre - half_len * axis
                texel = b.wall_texel_m
                size = (min(face_len / texel, wall_w), min(b.height_m / texel, wall_h))
                layers.append((origin, axis, _DOWN, texel, (wall_x0, wall_y0), size))
            if cam[2] < b.roof_down_m:
                texel = b.roof_texel_m * (b.roof_levels[0].shape[1] / max(roof_w, 1))
                origin = centre - b.length_m / 2 * along - b.width_m / 2 * across
                layers.append((origin, along, across, texel, (roof_x0, roof_y0), (roof_w, roof_h)))
            for origin, u, v, texel, (x0, y0), (w, h) in layers:
                hom = plane_homography(cam, R_nc, origin, u, v, texel, (x0, y0))
                if hom is None:
                    continue
                mx, my, mw = self._quarter_maps(hom)
                mask = cv2.inRange(
                    cv2.merge([mx, my, mw]), (x0, y0, 1e-9), (x0 + w - 1, y0 + h - 1, np.inf)
                )
                if not cv2.countNonZero(mask):
                    continue
                half_mask = self._half_mask(mask)
                cv2.copyTo(self._to_half(mx), half_mask, sx)
                cv2.copyTo(self._to_half(my), half_mask, sy)
                drawn = True
        if drawn:  # only the rows and columns the buildings cover
            x, y, w, h = cv2.boundingRect(_compare(sx, -50.0, cv2.CMP_GT))
            cv2.remap(
                atlas.image,
                sx[y : y + h, x : x + w],
                sy[y : y + h, x : x + w],
                cv2.INTER_LINEAR,
                dst=canvas[y : y + h, x : x + w],
                borderMode=cv2.BORDER_TRANSPARENT,
            )

    def _decal_level(self, decal: Decal, distance_m: float) -> int:
        footprint = distance_m / self._focal_px
        texel0 = decal.size_m / decal.levels[0].shape[1]
        return int(
            np.clip(math.floor(math.log2(max(footprint / texel0, 1.0))), 0, len(decal.levels) - 1)
        )

    def _draw_decal(
        self,
        image: np.ndarray,
        decal: Decal,
        cam: np.ndarray,
        R_nc: np.ndarray,  # noqa: N803
        position_ned_m: np.ndarray,
        R_ned_body: np.ndarray,  # noqa: N803
    ) -> None:
        if cam[2] >= decal.down_m:
            return
        px = self.project_points(decal.outline_ned(8), position_ned_m, R_ned_body)
        finite = px[np.all(np.isfinite(px), axis=1)]
        if len(finite) == 0:
            return
        if len(finite) < len(px):  # partly beyond the lens's field: search the whole image
            x0, y0, x1, y1 = 0, 0, self.width, self.height
        else:
            x0 = max(0, int(math.floor(finite[:, 0].min())) - 3)
            y0 = max(0, int(math.floor(finite[:, 1].min())) - 3)
            x1 = min(self.width, int(math.ceil(finite[:, 0].max())) + 4)
            y1 = min(self.height, int(math.ceil(finite[:, 1].max())) + 4)
        if x1 <= x0 or y1 <= y0:
            return
        level = self._decal_level(decal, float(np.linalg.norm(decal.center_ned - cam)))
        tex = decal.levels[level]
        texel = decal.size_m / tex.shape[1]
        h = decal.size_m / 2
        origin = decal.center_ned - h * decal.right_axis + h * decal.up_axis
        # Texel centres sit at (i + 0.5) texels from the edge, hence the -0.5 offset.
        hom = plane_homography(
            cam, R_nc, origin, decal.right_axis, -decal.up_axis, texel, (-0.5, -0.5)
        )
        if hom is None:
            return
        q = cv2.transform(self._rays_full[y0:y1, x0:x1], hom.astype(np.float32))
        x, y, w = cv2.split(q)
        fg = cv2.remap(
            tex,
            cv2.divide(x, w),
            cv2.divide(y, w),
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=(0, 0, 0, 0),
        )
        b, g, r, a = cv2.split(fg)
        a = cv2.min(a, _compare(w, 0.0, cv2.CMP_GT))  # rays that never reach the pad's plane
        if not cv2.countNonZero(a):
            return
        # The textures are premultiplied (drawn on black, then averaged with their alpha): the
        # colour goes on as it is, over the surface's (1 - alpha), or a pad's edge gets a dark fringe.
        cover = cv2.merge([a, a, a]).astype(np.float32) * np.float32(1.0 / 255.0)
        roi = image[y0:y1, x0:x1]
        under = cv2.multiply(roi.astype(np.float32), 1.0 - cover)
        roi[:] = (
            cv2.add(cv2.merge([b, g, r]).astype(np.float32), under).clip(0, 255).astype(np.uint8)
        )
