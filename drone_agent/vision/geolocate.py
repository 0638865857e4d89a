"""GeoLocation (the paper, docs/architecture.md): marker pixel + attitude + range → NED → lat/lon.

With ``[u, v, f(ρ)]`` the OCamCalib vector of the marker's pixel
(:meth:`FisheyeModel.ocam_vector`) and ``R = R_C^N`` the rotation from the
OCamCalib frame to NED (vehicle attitude × camera mount × frame swap),
the paper's model is ``χ_rel = s⁻¹ R [u, v, f(ρ)]ᵀ`` with the third row fixed
by the relative height ``H``: ``s = H⁻¹ (R31 u + R32 v + R33 f)``, then
``x_rel = s⁻¹ (R11 u + R12 v + R13 f)`` and ``y_rel = s⁻¹ (R21 u + R22 v + R23 f)``.
``χ_rel`` runs from the *lens* to the marker in NED; adding the lens position
(vehicle position + the rotated mount offset) gives the marker in NED, which
:class:`~skydrop_contracts.geo.LocalProjection` turns into latitude/longitude.

``H`` is the lens's height above the marker's surface. The 1-D range finder
measures along the tilted body z axis from its own mount, so
``H = r R_nb[2, 2] + (R_nb (p_rangefinder − p_lens))_down`` (tilt corrected).

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import numpy as np

from drone_agent.vision.fisheye import CameraCalibration, densified
from skydrop_contracts.geo import GeoPoint, LocalProjection, Ned

#: ocam = (y_cam, x_cam, -z_cam): this matrix takes OCamCalib vectors to camera vectors.
R_CAM_OCAM = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


class GeolocationError(ValueError):
    """The pixel's ray does not meet the marker's plane (it points at or above the horizon)."""


def rotation_ned_ocam(calibration: CameraCalibration, R_ned_body: np.ndarray) -> np.ndarray:  # noqa: N803
    """The paper's ``R_C^N``: OCamCalib camera vectors to NED."""
    return np.asarray(R_ned_body, np.float64) @ calibration.mount.R_body_cam @ R_CAM_OCAM


def lens_position_ned(
    calibration: CameraCalibration, position_ned_m: np.ndarray, R_ned_body: np.ndarray
) -> np.ndarray:  # noqa: N803
    return np.asarray(position_ned_m, np.float64) + np.asarray(R_ned_body, np.float64) @ np.array(
        calibration.mount.position_body_m
    )


def lens_height_from_range(
    calibration: CameraCalibration,
    range_m: float,
    R_ned_body: np.ndarray,  # noqa: N803
    rangefinder_position_body_m: tuple[float, float, float],
) -> float:
    """The lens's height above the surface under the range finder, tilt corrected, metres."""
    R = np.asarray(R_ned_body, np.float64)  # noqa: N806
    lever = R @ (
        np.array(rangefinder_position_body_m) - np.array(calibration.mount.position_body_m)
    )
    return float(range_m * R[2, 2] + lever[2])


def relative_position(
    calibration: CameraCalibration,
    center_px: tuple[float, float] | np.ndarray,
    R_ned_body: np.ndarray,  # noqa: N803
    height_m: float,
    outline_px: np.ndarray | None = None,
) -> np.ndarray:
    """``χ_rel`` = (x_rel, y_rel, H): lens → marker in NED, metres, from the marker's pixel (col, row).

    Given the H's outline (N, 2 pixels), the marker is its area centroid on the marker's plane
    instead: each point of the outline geolocated, then the centroid of the polygon they make.
    A centroid taken on any image plane (the pixel one or the lens's pinhole one) is not the
    image of the H's centre once the view is tilted: 1–4 cm off at 1–4 m with 5–12° of tilt.
    """
    if not height_m > 0:
        raise GeolocationError(f"relative height must be positive, got {height_m}")
    R = rotation_ned_ocam(calibration, R_ned_body)  # noqa: N806
    if outline_px is not None:
        on_plane = _plane_centroid(calibration, R, outline_px, height_m)
        if on_plane is not None:
            return on_plane
    u, v, f = calibration.model.ocam_vector(float(center_px[0]), float(center_px[1]))
    down = R[2, 0] * u + R[2, 1] * v + R[2, 2] * f
    if down <= 1e-9:
        raise GeolocationError("the marker pixel's ray does not point below the horizon")
    s = down / height_m
    x_rel = (R[0, 0] * u + R[0, 1] * v + R[0, 2] * f) / s
    y_rel = (R[1, 0] * u + R[1, 1] * v + R[1, 2] * f) / s
    return np.array([x_rel, y_rel, height_m])


def _plane_centroid(
    calibration: CameraCalibration,
    R_ned_ocam: np.ndarray,  # noqa: N803
    outline_px: np.ndarray,
    height_m: float,
) -> np.ndarray | None:
    """The area centroid of the outline on the plane ``height_m`` below the lens, as ``χ_rel``;
    None when part of it does not meet the plane or it has no area."""
    dense = densified(outline_px)
    rays = calibration.model.ocam_vector(dense[:, 0], dense[:, 1]) @ R_ned_ocam.T
    if np.any(rays[:, 2] <= 1e-9):
        return None
    x, y = (rays[:, :2] / rays[:, 2:] * height_m).T
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y  # the shoelace formula, in float64
    area = cross.sum() / 2.0
    if abs(area) < 1e-12:
        return None
    cx = float(((x + np.roll(x, -1)) * cross).sum() / (6.0 * area))
    cy = float(((y + np.roll(y, -1)) * cross).sum() / (6.0 * area))
    return np.array([cx, cy, height_m])


def marker_ned(
    calibration: CameraCalibration,
    center_px: tuple[float, float] | np.ndarray,
    position_ned_m: np.ndarray,
    R_ned_body: np.ndarray,  # noqa: N803
    height_m: float,
    outline_px: np.ndarray | None = None,
) -> np.ndarray:
    """The marker in the vehicle's NED frame: lens position + ``χ_rel``."""
    return lens_position_ned(calibration, position_ned_m, R_ned_body) + relative_position(
        calibration, center_px, R_ned_body, height_m, outline_px
    )


def marker_geo(projection: LocalProjection, ned: np.ndarray) -> GeoPoint:
    """NED (about the projection's reference) to latitude/longitude/AMSL."""
    return projection.to_geo(Ned(float(ned[0]), float(ned[1]), float(ned[2])))
