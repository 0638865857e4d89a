"""Camera geometry the renderer builds on: a plane's texture homography, where a pad
appears in the image, and a jittered "true" calibration for the simulated camera."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from drone_agent.vision.fisheye import CameraCalibration, CameraMount, FisheyeModel


@dataclass(frozen=True)
class MarkerProjection:
    """Where a pad appears in the image (pixels as (col, row), 0-based centres)."""

    center_px: np.ndarray | None  # (2,), None when behind the camera or outside the lens's view
    corners_px: (
        np.ndarray
    )  # (4, 2): texture top-left, top-right, bottom-right, bottom-left; NaN if unseen
    bbox_px: (
        tuple[float, float, float, float] | None
    )  # x0, y0, x1, y1 of the outline, clipped to the image
    visible: bool  # centre inside the image and the pad in front of the lens
    distance_m: float  # lens to pad centre


def plane_homography(
    cam_pos: np.ndarray,
    R_ned_cam: np.ndarray,  # noqa: N803
    origin: np.ndarray,
    u_axis: np.ndarray,
    v_axis: np.ndarray,
    texel_m: float,
    offset_px: tuple[float, float] = (0.0, 0.0),
) -> np.ndarray | None:
    """3 × 3 matrix taking a camera ray to (col·w, row·w, w) in a plane's texture.

    The plane is ``origin + s u + t v``; texel ``(col, row) = (s, t) / texel_m +
    offset``. ``w > 0`` exactly when the ray meets the plane in front of the
    lens. None when the lens lies in the plane.
    """
    n = np.cross(u_axis, v_axis)
    dist = float(n @ (origin - cam_pos))
    if abs(dist) < 1e-6:
        return None
    if dist < 0:
        n, dist = -n, -dist
    rel = cam_pos - origin
    row_s = (u_axis @ rel) * n + dist * u_axis
    row_t = (v_axis @ rel) * n + dist * v_axis
    m = np.stack([row_s / texel_m + offset_px[0] * n, row_t / texel_m + offset_px[1] * n, n])
    return m @ R_ned_cam


def perturbed_calibration(
    calibration: CameraCalibration,
    rng: np.random.Generator,
    center_px: float = 1.5,
    poly_rel: float = 0.004,
    mount_deg: float = 0.3,
) -> CameraCalibration:
    """A slightly different "true" camera: centre, focal polynomial and mount rotation jittered."""
    m = calibration.model
    scale = 1.0 + float(rng.normal(0.0, poly_rel))
    model = FisheyeModel(
        width=m.width,
        height=m.height,
        poly=tuple(a * scale ** (1 - i) for i, a in enumerate(m.poly)),
        center_row=m.center_row + float(rng.normal(0.0, center_px)),
        center_col=m.center_col + float(rng.normal(0.0, center_px)),
        c=m.c,
        d=m.d,
        e=m.e,
    )
    rpy = tuple(float(a + rng.normal(0.0, mount_deg)) for a in calibration.mount.rotation_rpy_deg)
    mount = CameraMount(position_body_m=calibration.mount.position_body_m, rotation_rpy_deg=rpy)  # type: ignore[arg-type]
    return replace(calibration, model=model, mount=mount)
