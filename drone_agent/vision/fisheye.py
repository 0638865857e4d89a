"""Polynomial fisheye camera model (Scaramuzza / OCamCalib) and the camera mount.

Frames, named here once for the whole project:

* **camera frame** ``cam``: x to the image's right (increasing column), y to the
  image's bottom (increasing row), z along the optical axis, out of the lens.
  Right-handed.
* **OCamCalib frame** ``ocam``: x along increasing *row*, y along increasing
  *column*, z = -optical axis. OCamCalib's own convention: a ray into the scene
  has negative z, ``f(rho) = a0 + a1 rho + ...`` with ``a0 < 0``.
  ``ocam = (y_cam, x_cam, -z_cam)``.
* **body frame** ``body``: PX4's FRD (x forward, y right, z down).
* **mount**: ``R_body_cam`` rotates camera vectors to body vectors. The nominal
  downward camera looks along body +z with the image's top toward the nose:
  x_cam = body +y, y_cam = body -x, z_cam = body +z. The calibration file's
  ``mount.rotation_rpy_deg`` is a further roll/pitch/yaw (applied about the
  body axes, ZYX order) on top of that nominal orientation.

Pixels are 0-based with pixel centres at integer coordinates (the convention
of OpenCV and of OCamCalib's C functions); a point is written ``(col, row)``
i.e. ``(x, y)`` in image order everywhere outside this module.

Calibration file (YAML or TOML; see ``calibration/default_fisheye.yaml``)::

    width: 900            # image size, pixels
    height: 720
    poly: [a0, a1, ...]   # cam2world polynomial f(rho), OCamCalib 'ss'
    inv_poly: [...]       # optional world2cam polynomial in theta; fitted if absent
    center_row: ...       # OCamCalib xc (row!)
    center_col: ...       # OCamCalib yc (column!)
    c: ...                # affine [[c, d], [e, 1]]
    d: ...
    e: ...
    mount:
      position_body_m: [x, y, z]   # lens position in FRD, metres
      rotation_rpy_deg: [r, p, y]  # extra rotation on top of the nominal down-look

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

DEFAULT_CALIBRATION_PATH = Path(__file__).with_name("calibration") / "default_fisheye.yaml"

#: Nominal down-looking mount: columns are the camera axes expressed in FRD.
R_BODY_CAM_NOMINAL = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def rotation_from_rpy(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """ZYX (yaw, then pitch, then roll) rotation matrix: body → reference frame."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _polyval_ascending(coeffs: np.ndarray, x: np.ndarray | float) -> np.ndarray:
    return np.polynomial.polynomial.polyval(x, coeffs)


def densified(outline_px: np.ndarray, step_px: float = 2.0) -> np.ndarray:
    """A closed pixel outline (N, 2) with points every ``step_px`` along its edges.

    A straight edge in fisheye pixels is curved on any plane: an outline taken off the
    image through the lens is densified first, so that its edges stay close to the shape's.
    Point k of edge i is ``pts[i] + (pts[i+1] - pts[i]) * k / steps[i]``, k < steps[i].
    """
    pts = np.asarray(outline_px, np.float64).reshape(-1, 2)
    seg = np.roll(pts, -1, axis=0) - pts
    steps = np.maximum(1, np.ceil(np.hypot(*seg.T) / step_px)).astype(int)
    i = np.repeat(np.arange(len(pts)), steps)
    k = np.arange(len(i)) - np.repeat(np.cumsum(steps) - steps, steps)
    return pts[i] + seg[i] * k[:, None] / steps[i][:, None]


@dataclass(frozen=True)
class FisheyeModel:
    """OCamCalib omnidirectional model for one image size."""

    width: int
    height: int
    poly: tuple[float, ...]
    center_row: float
    center_col: float
    c: float = 1.0
    d: float = 0.0
    e: float = 0.0
    inv_poly: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if not self.inv_poly:
            fitted = tuple(float(a) for a in self._fit_inverse_polynomial())
            object.__setattr__(self, "inv_poly", fitted)

    # ----------------------------------------------------------------- image → world

    def sensor_from_pixel(self, col: np.ndarray, row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Undo the affine and centre: OCamCalib sensor coordinates (u along rows, v along cols)."""
        dr = np.asarray(row, dtype=np.float64) - self.center_row
        dc = np.asarray(col, dtype=np.float64) - self.center_col
        inv_det = 1.0 / (self.c - self.d * self.e)
        u = inv_det * (dr - self.d * dc)
        v = inv_det * (-self.e * dr + self.c * dc)
        return u, v

    def ocam_vector(self, col: np.ndarray | float, row: np.ndarray | float) -> np.ndarray:
        """The unnormalised OCamCalib ray ``[u, v, f(rho)]`` of a pixel, shape (..., 3).

        This is the vector of the paper's GeoLocation formula.
        """
        u, v = self.sensor_from_pixel(np.asarray(col), np.asarray(row))
        rho = np.hypot(u, v)
        w = _polyval_ascending(np.asarray(self.poly), rho)
        return np.stack([u, v, w], axis=-1)

    def pixel_to_ray(self, col: np.ndarray | float, row: np.ndarray | float) -> np.ndarray:
        """Unit ray in the camera frame (z forward) for pixels, shape (..., 3)."""
        o = self.ocam_vector(col, row)
        ray = np.stack([o[..., 1], o[..., 0], -o[..., 2]], axis=-1)
        return ray / np.linalg.norm(ray, axis=-1, keepdims=True)

    # ----------------------------------------------------------------- world → image

    def ray_to_pixel(self, rays_cam: np.ndarray) -> np.ndarray:
        """Camera-frame rays (..., 3) to pixels (..., 2) as (col, row).

        Uses the inverse polynomial in theta (angle from the sensor plane, as
        OCamCalib's ``world2cam``). Rays outside the lens's field of view
        (beyond the image corners; a fisheye may see past 90°) give NaN.
        """
        rays = np.asarray(rays_cam, dtype=np.float64)
        x_o, y_o, z_o = rays[..., 1], rays[..., 0], -rays[..., 2]
        norm = np.hypot(x_o, y_o)
        theta = np.arctan2(z_o, norm)
        rho = _polyval_ascending(np.asarray(self.inv_poly), theta)
        with np.errstate(invalid="ignore", divide="ignore"):
            scale = np.where(norm > 1e-12, rho / norm, 0.0)
        u = x_o * scale
        v = y_o * scale
        row = u * self.c + v * self.d + self.center_row
        col = u * self.e + v + self.center_col
        out = np.stack([col, row], axis=-1)
        outside = theta > self.max_theta_rad()
        if np.any(outside):
            out = np.where(outside[..., None], np.nan, out)
        return out

    def max_theta_rad(self) -> float:
        """OCamCalib theta (angle below the sensor plane is negative) of the widest valid ray."""
        rho = self.max_rho_px() * 1.05
        return float(math.atan2(_polyval_ascending(np.asarray(self.poly), rho), rho))

    def max_rho_px(self) -> float:
        """Largest sensor radius inside the image (corner distance), pixels."""
        corners_col = np.array([0.0, self.width - 1.0, 0.0, self.width - 1.0])
        corners_row = np.array([0.0, 0.0, self.height - 1.0, self.height - 1.0])
        u, v = self.sensor_from_pixel(corners_col, corners_row)
        return float(np.max(np.hypot(u, v)))

    def _fit_inverse_polynomial(self, max_degree: int = 14) -> np.ndarray:
        """Least-squares polynomial rho(theta) over the image, as OCamCalib's findinvpoly."""
        rho = np.linspace(0.0, self.max_rho_px() * 1.05, 2000)
        z = _polyval_ascending(np.asarray(self.poly), rho)
        theta = np.arctan2(z, rho)  # z negative: theta in (-pi/2, ...)
        best: np.ndarray | None = None
        for degree in range(4, max_degree + 1):
            coeffs = np.polynomial.polynomial.polyfit(theta, rho, degree)
            err = np.max(np.abs(_polyval_ascending(coeffs, theta) - rho))
            best = coeffs
            if err < 0.01:
                break
        assert best is not None
        return best

    # ----------------------------------------------------------------- helpers

    def pixel_grid_rays(self) -> np.ndarray:
        """Camera-frame unit rays of every pixel centre, shape (height, width, 3)."""
        rows, cols = np.mgrid[0 : self.height, 0 : self.width].astype(np.float64)
        return self.pixel_to_ray(cols, rows)

    def scaled(self, width: int, height: int) -> FisheyeModel:
        """The same lens on a sensor resampled to ``width`` × ``height``.

        A per-axis rescale of the image (sx = width ratio, sy = height ratio)
        keeps the model exact: the affine becomes ``[[c sy/sx, d sy/sx], [e, 1]]``
        after factoring ``sx`` into the sensor coordinates, so ``rho`` scales by
        ``sx`` and ``a_i`` by ``sx^(1 - i)``. Pixel centres map as
        ``p' = (p + 0.5) s - 0.5``.
        """
        sx = width / self.width
        sy = height / self.height
        poly = tuple(a * sx ** (1 - i) for i, a in enumerate(self.poly))
        return FisheyeModel(
            width=width,
            height=height,
            poly=poly,
            center_row=(self.center_row + 0.5) * sy - 0.5,
            center_col=(self.center_col + 0.5) * sx - 0.5,
            c=self.c * sy / sx,
            d=self.d * sy / sx,
            e=self.e,
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "width": self.width,
            "height": self.height,
            "poly": list(self.poly),
            "inv_poly": list(self.inv_poly),
            "center_row": self.center_row,
            "center_col": self.center_col,
            "c": self.c,
            "d": self.d,
            "e": self.e,
        }


@dataclass(frozen=True)
class CameraMount:
    """Where the camera sits on the airframe."""

    position_body_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation_rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def R_body_cam(self) -> np.ndarray:  # noqa: N802 - rotation matrices keep their math names
        r, p, y = (math.radians(a) for a in self.rotation_rpy_deg)
        return rotation_from_rpy(r, p, y) @ R_BODY_CAM_NOMINAL


@dataclass(frozen=True)
class CameraCalibration:
    """A calibration file: the lens model and the mount."""

    model: FisheyeModel
    mount: CameraMount = field(default_factory=CameraMount)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CameraCalibration:
        try:
            mount_data = data.get("mount", {}) or {}
            model = FisheyeModel(
                width=int(data["width"]),
                height=int(data["height"]),
                poly=tuple(float(a) for a in data["poly"]),
                inv_poly=tuple(float(a) for a in data.get("inv_poly", ()) or ()),
                center_row=float(data["center_row"]),
                center_col=float(data["center_col"]),
                c=float(data.get("c", 1.0)),
                d=float(data.get("d", 0.0)),
                e=float(data.get("e", 0.0)),
            )
            mount = CameraMount(
                position_body_m=tuple(
                    float(x) for x in mount_data.get("position_body_m", (0, 0, 0))
                ),  # type: ignore[arg-type]
                rotation_rpy_deg=tuple(
                    float(x) for x in mount_data.get("rotation_rpy_deg", (0, 0, 0))
                ),  # type: ignore[arg-type]
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"invalid camera calibration: {exc}") from exc
        if len(model.poly) < 2 or model.poly[0] >= 0:
            raise ValueError(
                "invalid camera calibration: poly needs a0 < 0 (OCamCalib rays have negative z)"
            )
        if len(mount.position_body_m) != 3 or len(mount.rotation_rpy_deg) != 3:
            raise ValueError("invalid camera calibration: mount vectors need three values")
        return cls(model=model, mount=mount)

    @classmethod
    def load(cls, path: str | Path = DEFAULT_CALIBRATION_PATH) -> CameraCalibration:
        path = Path(path)
        text = path.read_text()
        data = tomllib.loads(text) if path.suffix == ".toml" else yaml.safe_load(text)
        if not isinstance(data, dict):
            raise ValueError(f"invalid camera calibration {path}: not a mapping")
        return cls.from_dict(data)

    def to_dict(self) -> dict[str, Any]:
        data = self.model.to_dict()
        data["mount"] = {
            "position_body_m": list(self.mount.position_body_m),
            "rotation_rpy_deg": list(self.mount.rotation_rpy_deg),
        }
        return data

    def with_model(self, model: FisheyeModel) -> CameraCalibration:
        return replace(self, model=model)
