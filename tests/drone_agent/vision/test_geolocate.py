"""GeoLocation against the simulator's renderer: altitudes 0.5–15 m, tilts to 25°, all image regions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drone_agent.sim.camera import CameraRenderer, perturbed_calibration
from drone_agent.sim.world import World
from drone_agent.vision.detectors.classical import H_TEMPLATE_OUTLINE, undistorted_centroid
from drone_agent.vision.fisheye import CameraCalibration, densified, rotation_from_rpy
from drone_agent.vision.geolocate import (
    R_CAM_OCAM,
    GeolocationError,
    lens_height_from_range,
    marker_geo,
    marker_ned,
    relative_position,
    rotation_ned_ocam,
)
from skydrop_contracts.geo import distance_m
from tests.support.narrow import known

from .conftest import RANGEFINDER_BODY_M, marker_down, range_reading


def _poses(
    rng: np.random.Generator, renderer: CameraRenderer, world: World, n: int
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Random vehicle poses (0.5–15 m, tilt ≤ 25°) that see the marker, spread over the image."""
    m = world.marker("destination")
    out: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    while len(out) < n:
        h = float(rng.uniform(0.5, 15.0))
        tilt = math.radians(float(rng.uniform(0, 25)))
        az = float(rng.uniform(0, 2 * math.pi))
        R = rotation_from_rpy(
            tilt * math.cos(az), tilt * math.sin(az), float(rng.uniform(-math.pi, math.pi))
        )  # noqa: N806
        off = rng.uniform(-1.6, 1.6, 2) * h
        pos = np.array([m.north_m + off[0], m.east_m + off[1], marker_down(world) - h])
        proj = renderer.project_marker("destination", pos, R)
        if proj.visible:
            out.append((pos, R, known(proj.center_px)))
    return out


def test_fix_matches_the_true_marker_everywhere_in_the_image(
    renderer: CameraRenderer, world: World, calibration: CameraCalibration
) -> None:
    rng = np.random.default_rng(4)
    poses = _poses(rng, renderer, world, 300)
    m = world.marker("destination")
    truth = np.array([m.north_m, m.east_m, marker_down(world)])
    cols = np.array([c[0] for _, _, c in poses])
    assert cols.min() < 60 and cols.max() > 840  # the image's side edges are covered
    for pos, R, center in poses:  # noqa: N806
        r = range_reading(pos, R, truth[2])
        h = lens_height_from_range(calibration, r, R, RANGEFINDER_BODY_M)
        fix = marker_ned(calibration, center, pos, R, h)
        assert np.linalg.norm(fix - truth) < 0.005 + 0.0005 * h, (pos, center)


def test_lat_lon_of_the_fix_is_the_worlds_marker(
    renderer: CameraRenderer, world: World, calibration: CameraCalibration
) -> None:
    m = world.marker("destination")
    pos = np.array([m.north_m + 2.0, m.east_m - 3.0, marker_down(world) - 9.0])
    R = rotation_from_rpy(0.1, -0.05, 1.0)  # noqa: N806
    center = known(renderer.project_marker("destination", pos, R).center_px)
    h = lens_height_from_range(
        calibration, range_reading(pos, R, marker_down(world)), R, RANGEFINDER_BODY_M
    )
    geo = marker_geo(world.projection, marker_ned(calibration, center, pos, R, h))
    assert distance_m(geo, world.marker_geo("destination")) < 0.01
    assert geo.alt_amsl == pytest.approx(m.alt_amsl, abs=0.01)


def test_tilt_is_corrected_in_the_height() -> None:
    cal = CameraCalibration.load()
    R = rotation_from_rpy(math.radians(25), 0.0, 0.0)  # noqa: N806
    # A beam tilted 25° reads longer than the height; the lens sits 0.2 m below the CoM and 0.25 m ahead.
    pos = np.array([0.0, 0.0, -10.0])
    r = range_reading(pos, R, 0.0)
    assert r > 10.0
    lens_down = (pos + R @ np.array(cal.mount.position_body_m))[2]
    assert lens_height_from_range(cal, r, R, RANGEFINDER_BODY_M) == pytest.approx(
        -lens_down, abs=1e-9
    )


def test_calibration_error_gives_a_bounded_error(
    renderer: CameraRenderer, world: World, calibration: CameraCalibration
) -> None:
    """The simulator's "true" lens differs slightly from the agent's: errors stay a few cm at 10 m."""
    true_cal = perturbed_calibration(calibration, np.random.default_rng(2))
    true_view = CameraRenderer(true_cal, renderer.scene)
    m = world.marker("destination")
    truth = np.array([m.north_m, m.east_m, marker_down(world)])
    errors = []
    for pos, R, _ in _poses(np.random.default_rng(9), true_view, world, 60):  # noqa: N806
        center = known(true_view.project_marker("destination", pos, R).center_px)
        h = lens_height_from_range(
            calibration, range_reading(pos, R, truth[2]), R, RANGEFINDER_BODY_M
        )
        errors.append(np.linalg.norm((marker_ned(calibration, center, pos, R, h) - truth)[:2]) / h)
    assert 0.0005 < float(np.median(errors)) < 0.03


def test_rays_that_miss_the_plane_are_refused(calibration: CameraCalibration) -> None:
    with pytest.raises(GeolocationError):
        relative_position(calibration, (450.0, 360.0), np.eye(3), 0.0)
    upside_down = rotation_from_rpy(math.pi, 0.0, 0.0)
    with pytest.raises(GeolocationError):
        relative_position(calibration, (450.0, 360.0), upside_down, 5.0)


def _h_outline_in_image(
    calibration: CameraCalibration,
    R: np.ndarray,  # noqa: N803
    height_m: float,
    center_ne: tuple[float, float],
    yaw_rad: float,
) -> np.ndarray:
    """The pixels of a 0.42 x 0.6 m H lying on the plane height_m below the lens, centred at
    center_ne (from the lens), its edges sampled every centimetre (they are curves in the image)."""
    template = H_TEMPLATE_OUTLINE.reshape(-1, 2).astype(np.float64)
    ground = densified((template - template.mean(axis=0)) / 100.0, step_px=0.01)  # metres
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    ne = ground @ np.array([[c, s], [-s, c]]) + center_ne
    return _pixels(calibration, R, np.column_stack([ne, np.full(len(ne), height_m)]))


def _pixels(calibration: CameraCalibration, R: np.ndarray, rel_ned: np.ndarray) -> np.ndarray:  # noqa: N803
    """Where directions from the lens (NED, (N, 3)) appear in the image."""
    rays_cam = rel_ned @ rotation_ned_ocam(calibration, R) @ R_CAM_OCAM.T  # NED -> OCam -> camera
    return calibration.model.ray_to_pixel(rays_cam)


@pytest.mark.parametrize(
    ("height_m", "rpy_deg", "center_ne"),
    [(1.5, (9.0, -6.0, 30.0), (0.3, -0.2)), (2.0, (-12.0, 8.0, 120.0), (-0.5, 0.4))],
)
def test_an_outline_is_geolocated_at_its_centroid_on_the_ground(
    calibration: CameraCalibration,
    height_m: float,
    rpy_deg: tuple[float, float, float],
    center_ne: tuple[float, float],
) -> None:
    """Tilted, the H's centroid on any image plane is centimetres off its centre on the ground;
    the outline's centroid taken on the ground plane is the centre."""
    R = rotation_from_rpy(*(math.radians(a) for a in rpy_deg))  # noqa: N806
    outline = _h_outline_in_image(calibration, R, height_m, center_ne, 0.4)
    truth = np.array([*center_ne, height_m])
    on_ground = relative_position(calibration, (0.0, 0.0), R, height_m, outline)
    assert np.linalg.norm(on_ground - truth) < 0.001
    image_centroid = undistorted_centroid(outline, calibration.model)
    assert image_centroid is not None
    assert (
        np.linalg.norm(relative_position(calibration, image_centroid, R, height_m) - truth) > 0.01
    )


def test_an_outline_that_leaves_the_plane_falls_back_to_the_centre(
    calibration: CameraCalibration,
) -> None:
    """An outline with a point whose ray misses the plane cannot be measured there."""
    R = rotation_from_rpy(math.radians(70.0), 0.0, 0.0)  # noqa: N806  # looks west: the horizon in view
    outline = _h_outline_in_image(calibration, R, 5.0, (0.0, -8.0), 0.0)
    sky = _pixels(calibration, R, np.array([[0.0, -10.0, -1.0]]))  # west, a little up
    assert np.isfinite(sky).all()
    center = tuple(outline.mean(axis=0))
    with_sky = relative_position(calibration, center, R, 5.0, np.vstack([outline, sky]))
    assert np.allclose(with_sky, relative_position(calibration, center, R, 5.0))
    assert (
        np.linalg.norm(relative_position(calibration, center, R, 5.0, outline)[:2] - (0, -8)) < 0.01
    )
