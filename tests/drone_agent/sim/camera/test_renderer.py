"""The renderer's geometry against the fisheye model, its layering, and its effects."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from pydantic import ValidationError

from drone_agent.sim.camera import CameraEffects, CameraRenderer, Scene, perturbed_calibration
from drone_agent.sim.camera.designs import MarkerDesign, marker_texture, texture_pyramid
from drone_agent.sim.camera.scene import BuildingSurface, Decal
from drone_agent.sim.world import World
from drone_agent.vision.fisheye import CameraCalibration, rotation_from_rpy
from tests.support.narrow import known

from .conftest import above


def _h_centroid_px(
    renderer: CameraRenderer, image: np.ndarray, marker: str, pos: np.ndarray, R: np.ndarray
) -> np.ndarray:  # noqa: N803
    """Centre of the rendered H found on the pad's plane, projected back to the image.

    The pad is sampled on a uniform metric grid (inverse perspective mapping
    through the model), so the light H's area centroid is the pad centre
    whatever the fisheye distortion; the renderer placed it, the model finds it.
    """
    d = renderer.scene.decal(marker)
    g = np.linspace(-0.68, 0.68, 500)
    rr, uu = np.meshgrid(g, g)
    pts = d.center_ned + rr[..., None] * d.right_axis + uu[..., None] * d.up_axis
    px = renderer.project_points(pts.reshape(-1, 3), pos, R).reshape(500, 500, 2).astype(np.float32)
    gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    sampled = cv2.remap(gray, px[..., 0], px[..., 1], cv2.INTER_LINEAR, borderValue=0)
    h = sampled > 150
    assert h.sum() > 1000, "the H must be inside the image"
    centre = np.array([rr[h].mean(), uu[h].mean()])
    ned = d.center_ned + centre[0] * d.right_axis + centre[1] * d.up_axis
    return renderer.project_points(ned[None, :], pos, R)[0]


@pytest.mark.parametrize(
    ("height_m", "north_off", "east_off", "rpy_deg"),
    [
        (10.0, 0.0, 0.0, (0, 0, 0)),
        (3.0, 0.4, -0.3, (5, -4, 30)),
        (8.0, -5.0, 3.0, (0, 0, 0)),  # marker ahead and right: the image top-right
        (6.0, -4.0, -5.0, (12, 10, -60)),  # towards the edge, tilted
        (15.0, -12.0, -6.0, (-20, 15, 100)),  # 25° tilt, at the left edge (col ~21)
        (1.2, 0.0, 0.0, (0, 0, 0)),  # the pad fills the image
    ],
)
def test_marker_centre_round_trips_through_the_model(
    clean_renderer: CameraRenderer,
    world: World,
    height_m: float,
    north_off: float,
    east_off: float,
    rpy_deg: tuple[float, float, float],
) -> None:
    pos = above(world, "destination", height_m, north_off, east_off)
    R = rotation_from_rpy(*(math.radians(a) for a in rpy_deg))  # noqa: N806
    proj = clean_renderer.project_marker("destination", pos, R)
    assert proj.visible and proj.center_px is not None
    image = clean_renderer.render(pos, R)
    assert image.shape == (720, 900, 3) and image.dtype == np.uint8
    found = _h_centroid_px(clean_renderer, image, "destination", pos, R)
    assert np.linalg.norm(found - proj.center_px) < 1.0


def test_marker_projection_bbox_contains_corners_and_flags_unseen(
    clean_renderer: CameraRenderer, world: World
) -> None:
    R = np.eye(3)  # noqa: N806
    proj = clean_renderer.project_marker(
        "destination", above(world, "destination", 10.0, 1.0, 1.0), R
    )
    x0, y0, x1, y1 = known(proj.bbox_px)
    assert np.all(
        (proj.corners_px >= [x0 - 1e-6, y0 - 1e-6]) & (proj.corners_px <= [x1 + 1e-6, y1 + 1e-6])
    )
    assert 20 < x1 - x0 < 120  # 1.5 m from ~10 m: tens of pixels
    far = clean_renderer.project_marker(
        "destination", above(world, "destination", 2.0, 40.0, 0.0), R
    )
    assert not far.visible
    below_roof = clean_renderer.project_marker("destination", above(world, "destination", -3.0), R)
    assert not below_roof.visible


def _solid(color: tuple[int, ...], shape: tuple[int, int]) -> np.ndarray:
    return np.full((*shape, len(color)), color, np.uint8)


def test_ground_roof_wall_and_sky_are_layered_correctly(calibration: CameraCalibration) -> None:
    green, red, blue = (0, 200, 0), (0, 0, 200), (200, 0, 0)
    building = BuildingSurface(
        name="b",
        north_m=0.0,
        east_m=0.0,
        length_m=10.0,
        width_m=6.0,
        heading_rad=math.radians(30),
        roof_down_m=-8.0,
        ground_down_m=0.0,
        roof_levels=(_solid(red, (600, 1000)),),
        roof_texel_m=0.01,
        wall=_solid(blue, (160, 200)),
        wall_texel_m=0.05,
    )
    scene = Scene(
        ground_levels=(_solid(green, (256, 256)),), ground_texel_m=0.05, buildings=(building,)
    )
    r = CameraRenderer(calibration, scene, effects=CameraEffects.none())
    pos = np.array([-7.0, -3.0, -14.0])
    R = rotation_from_rpy(math.radians(20), 0.0, 0.0)  # noqa: N806
    img = r.render(pos, R)
    along = np.array([math.cos(math.radians(30)), math.sin(math.radians(30)), 0.0])
    across = np.array([-math.sin(math.radians(30)), math.cos(math.radians(30)), 0.0])
    probes = {
        "roof": (np.array([0.0, 0.0, -8.0]) - 2.0 * along, red),
        "ground": (np.array([-12.0, -8.0, 0.0]), green),
        "wall": (
            np.array([0.0, 0.0, -4.0]) - 5.0 * along + 0.5 * across,
            blue,
        ),  # the face toward the vehicle
    }
    for name, (point, color) in probes.items():
        col, row = r.project_points(point[None, :], pos, R)[0]
        assert 0 <= col < 900 and 0 <= row < 720, name
        pixel = img[int(round(row)), int(round(col))]
        assert np.abs(pixel.astype(int) - color).max() < 30, (name, pixel)

    # Rolled 20° right, the lens sees past the horizon at the image's left edge: sky; level, it does not.
    def is_sky(im: np.ndarray) -> list[bool]:
        return [bool(np.abs(im[y, 0].astype(int) - scene.sky_bgr).max() < 30) for y in (120, 620)]

    assert all(is_sky(img))
    assert not any(is_sky(r.render(pos, np.eye(3))))


def test_same_seed_same_frame_and_effects_change_it(
    calibration: CameraCalibration, world: World
) -> None:
    pos = above(world, "destination", 7.0, 1.0, -1.0)
    R = np.eye(3)  # noqa: N806
    fx = CameraEffects(motion_blur_px=3.0, noise_std=6.0, brightness=1.0, brightness_variation=0.0)
    a = CameraRenderer(calibration, world, effects=fx, seed=5).render(pos, R, 1.0)
    b = CameraRenderer(calibration, world, effects=fx, seed=5).render(pos, R, 1.0)
    assert np.array_equal(a, b)
    r = CameraRenderer(calibration, world, effects=CameraEffects.none(), seed=5)
    clean = r.render(pos, R)
    noisy = cv2.absdiff(a, clean)
    assert 2.0 < float(noisy.mean()) < 30.0
    r.set_effects(
        CameraEffects(motion_blur_px=0, noise_std=0, brightness=1.5, brightness_variation=0)
    )
    bright = r.render(pos, R)
    assert float(bright.mean()) == pytest.approx(min(255.0, 1.5 * float(clean.mean())), rel=0.12)
    r.set_effects(
        CameraEffects(motion_blur_px=0, noise_std=0, brightness_variation=0, jpeg_quality=10)
    )
    assert 0.5 < float(cv2.absdiff(r.render(pos, R), clean).mean()) < 20.0

    def sharpness(im: np.ndarray) -> float:
        return float(cv2.Laplacian(cv2.cvtColor(im, cv2.COLOR_BGR2GRAY), cv2.CV_32F).var())

    r.set_effects(CameraEffects(motion_blur_px=6.0, noise_std=0, brightness_variation=0))
    assert sharpness(r.render(pos, R)) < sharpness(clean)


def test_brightness_varies_slowly_with_time(calibration: CameraCalibration, world: World) -> None:
    r = CameraRenderer(
        calibration,
        world,
        effects=CameraEffects(motion_blur_px=0, noise_std=0, brightness_variation=0.3),
        seed=1,
    )
    pos, R = above(world, "destination", 7.0), np.eye(3)  # noqa: N806
    means = [float(r.render(pos, R, t).mean()) for t in (0.0, 0.033, 10.0)]
    assert abs(means[0] - means[1]) < 1.5  # one frame apart: nearly equal
    assert abs(means[0] - means[2]) > 1.5  # seconds apart: changed


@pytest.mark.parametrize(
    "bad",
    [
        {"motion_blur_px": -1},
        {"noise_std": 1000},
        {"jpeg_quality": 0},
        {"brightness": 0},
        {"blur": 1},
    ],
)
def test_effects_reject_out_of_range_values(bad: dict[str, float]) -> None:
    with pytest.raises(ValidationError):
        CameraEffects(**bad)


def test_perturbed_calibration_is_close_but_different(calibration: CameraCalibration) -> None:
    true = perturbed_calibration(calibration, np.random.default_rng(0))
    rays = calibration.model.pixel_to_ray(
        np.array([100.0, 450.0, 800.0]), np.array([100.0, 360.0, 600.0])
    )
    diff = np.linalg.norm(
        true.model.ray_to_pixel(rays) - calibration.model.ray_to_pixel(rays), axis=1
    )
    assert np.all(diff < 8.0) and np.any(diff > 0.05)
    assert true.mount.rotation_rpy_deg != calibration.mount.rotation_rpy_deg


def test_ground_decal_is_drawn_on_a_sloped_view(calibration: CameraCalibration) -> None:
    tex = marker_texture(MarkerDesign.named("h_circle_inverse"), 256)
    decal = Decal("pad", 3.0, -2.0, 0.0, 0.4, 1.5, tuple(texture_pyramid(tex, 8)))
    scene = Scene(
        ground_levels=(_solid((0, 200, 0), (128, 128)),), ground_texel_m=0.05, decals=(decal,)
    )
    r = CameraRenderer(calibration, scene, effects=CameraEffects.none())
    pos, R = np.array([0.0, 0.0, -5.0]), rotation_from_rpy(0.1, -0.1, 0.0)  # noqa: N806
    proj = r.project_marker("pad", pos, R)
    img = r.render(pos, R)
    c = np.round(known(proj.center_px)).astype(int)
    assert proj.visible
    assert img[c[1], c[0]].mean() < 120  # the inverse design: a dark H on a light disc
    assert scene.marker_names == ("pad",)
    with pytest.raises(KeyError):
        r.project_marker("nope", pos, R)


@pytest.mark.parametrize("height_m", [2.0, 6.0, 14.0])  # the full texture and two mip levels
def test_paint_of_the_surfaces_own_colour_leaves_no_edge(
    calibration: CameraCalibration, height_m: float
) -> None:
    # A bare H with a ring, painted the ground's grey: its edges are where the texture's alpha
    # is partial, and a composite of unpremultiplied colour darkened them into a visible outline.
    grey = (150, 150, 150)
    design = MarkerDesign(shape="none", border=True, h_color=grey)
    decal = Decal(
        "pad", 0.0, 0.0, 0.0, 0.0, 1.2, tuple(texture_pyramid(marker_texture(design, 512), 8))
    )
    scene = Scene(ground_levels=(_solid(grey, (128, 128)),), ground_texel_m=0.05, decals=(decal,))
    r = CameraRenderer(calibration, scene, effects=CameraEffects.none())
    pos = np.array([0.0, 0.0, -height_m])
    x0, y0, x1, y1 = np.round(known(r.project_marker("pad", pos, np.eye(3)).bbox_px)).astype(int)
    around_pad = r.render(pos, np.eye(3))[y0 - 3 : y1 + 4, x0 - 3 : x1 + 4]
    assert np.abs(around_pad.astype(int) - 150).max() <= 2
