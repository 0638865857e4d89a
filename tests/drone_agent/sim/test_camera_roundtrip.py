"""The simulator's camera puts the marker where the agent's fisheye model says it is (within 1 px).

The renderer draws the scene from the true pose; here the pad's centre is found
in the rendered image alone (the crossing of the dark pad's diagonals) and
compared with ``FisheyeModel.ray_to_pixel`` of the marker centre through the
mount: the path the agent's geolocation inverts. Poses: straight above, offset,
tilted as when braking, and yawed.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from drone_agent.sim.camera import CameraEffects, CameraRenderer
from drone_agent.sim.rotation import quat_from_euler, quat_to_mat
from drone_agent.sim.world import World
from drone_agent.vision.fisheye import CameraCalibration


def _pad_centre_px(image: np.ndarray, near: np.ndarray) -> np.ndarray:
    """Centre of the dark square pad around ``near``, from the image alone.

    The pad's four corners (contour -> polygon -> sub-pixel refinement) and the
    crossing of its diagonals: a projective invariant, so the centre even when
    the pad is seen at an angle (the blob centroid would not be).
    """
    gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    dark = (cv2.GaussianBlur(gray, (3, 3), 0) < 90).astype(np.uint8)
    contours, _ = cv2.findContours(dark, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    point = (float(near[0]), float(near[1]))
    inside = [c for c in contours if cv2.pointPolygonTest(c, point, False) >= 0]
    pad = max(inside or contours, key=cv2.contourArea)
    quad = (
        cv2.approxPolyDP(pad, 0.04 * cv2.arcLength(pad, True), True)
        .reshape(-1, 2)
        .astype(np.float32)
    )
    assert len(quad) == 4, f"pad outline is not a quadrilateral: {len(quad)} corners"
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 0.01)
    corners = cv2.cornerSubPix(gray, quad.reshape(-1, 1, 2), (5, 5), (-1, -1), criteria).reshape(
        -1, 2
    )
    p1, p2, p3, p4 = corners.astype(np.float64)
    d1, d2 = p3 - p1, p4 - p2
    t_, _ = np.linalg.solve(np.array([d1, -d2]).T, p2 - p1)
    return p1 + t_ * d1


@pytest.fixture(scope="module")
def camera() -> tuple[World, CameraCalibration, CameraRenderer]:
    world = World.load()
    calibration = CameraCalibration.load()
    return (
        world,
        calibration,
        CameraRenderer(calibration, world, effects=CameraEffects.none(), seed=0),
    )


@pytest.mark.parametrize(
    ("offset_ne_m", "height_m", "rpy_deg"),
    [
        ((0.0, 0.0), 8.0, (0.0, 0.0, 0.0)),
        ((1.5, -1.0), 10.0, (0.0, 0.0, 0.0)),
        ((0.5, 0.5), 6.0, (4.0, -6.0, 0.0)),
        ((-1.0, 2.0), 12.0, (2.0, 3.0, 40.0)),
    ],
)
def test_rendered_marker_centre_matches_the_fisheye_model(
    camera: tuple[World, CameraCalibration, CameraRenderer],
    offset_ne_m: tuple[float, float],
    height_m: float,
    rpy_deg: tuple[float, float, float],
) -> None:
    world, calibration, renderer = camera
    marker = world.marker("destination")
    roof_down = world.ground_alt_amsl - marker.alt_amsl
    position = np.array(
        [marker.north_m + offset_ne_m[0], marker.east_m + offset_ne_m[1], roof_down - height_m]
    )
    r_ned_body = np.array(quat_to_mat(quat_from_euler(*(math.radians(a) for a in rpy_deg))))
    image = renderer.render(position, r_ned_body, 0.0)
    # The agent's side: pixel of the marker centre through the mount and the lens model.
    r_body_cam = calibration.mount.R_body_cam
    lens = position + r_ned_body @ np.array(calibration.mount.position_body_m)
    centre = np.array([marker.north_m, marker.east_m, roof_down])
    ray_cam = (r_ned_body @ r_body_cam).T @ (centre - lens)
    expected = calibration.model.ray_to_pixel(ray_cam[None, :])[0]
    assert np.all(np.isfinite(expected))
    measured = _pad_centre_px(image, expected)
    assert np.linalg.norm(measured - expected) < 1.0
