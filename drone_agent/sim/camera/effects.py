"""Image degradations of a real drone camera, each adjustable and seeded.

Applied in this order: motion blur from vibration (a line kernel of random
direction whose length is drawn per frame), slow brightness changes (clouds,
auto-exposure hunting), sensor noise, and JPEG artefacts. The MJPEG stream
compresses every frame anyway; ``jpeg_quality`` here is for consumers of raw
frames that should still see compression artefacts (the training set).
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from pydantic import BaseModel, ConfigDict, Field


class CameraEffects(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    motion_blur_px: float = Field(
        1.0, ge=0.0, le=40.0, description="std of the per-frame vibration blur length, px"
    )
    brightness: float = Field(1.0, gt=0.0, le=4.0, description="mean exposure gain")
    brightness_variation: float = Field(
        0.1, ge=0.0, le=0.9, description="relative amplitude of slow exposure changes"
    )
    noise_std: float = Field(2.0, ge=0.0, le=60.0, description="sensor noise std, digital numbers")
    jpeg_quality: int | None = Field(
        None, ge=5, le=100, description="JPEG round trip quality; None: none"
    )

    @classmethod
    def none(cls) -> CameraEffects:
        """A perfect camera: no blur, no exposure change, no noise, no compression."""
        return cls(motion_blur_px=0.0, brightness=1.0, brightness_variation=0.0, noise_std=0.0)


def line_kernel(length_px: float, angle_rad: float) -> np.ndarray:
    """Normalised motion-blur kernel: a segment of ``length_px`` at ``angle_rad``, bilinear splats."""
    k = int(math.ceil(length_px)) | 1
    kernel = np.zeros((k + 2, k + 2), np.float32)
    c = (k + 1) / 2.0
    dx, dy = math.cos(angle_rad), math.sin(angle_rad)
    for t in np.linspace(-length_px / 2, length_px / 2, 4 * k + 1):
        x, y = c + t * dx, c + t * dy
        x0, y0 = int(math.floor(x)), int(math.floor(y))
        fx, fy = x - x0, y - y0
        kernel[y0, x0] += (1 - fx) * (1 - fy)
        kernel[y0, x0 + 1] += fx * (1 - fy)
        kernel[y0 + 1, x0] += (1 - fx) * fy
        kernel[y0 + 1, x0 + 1] += fx * fy
    return kernel / kernel.sum()


class EffectsPipeline:
    """Applies :class:`CameraEffects` to frames of one size; owns its random state."""

    _NOISE_MARGIN = 32

    def __init__(self, effects: CameraEffects, width: int, height: int, seed: int = 0) -> None:
        self.effects = effects
        self._rng = np.random.default_rng(seed)
        # Slow exposure drift: a few sines of random period and phase, a function of time.
        self._periods_s = self._rng.uniform(3.0, 30.0, 3)
        self._phases = self._rng.uniform(0, 2 * math.pi, 3)
        self._noise_pos: np.ndarray | None = None
        self._noise_neg: np.ndarray | None = None
        if effects.noise_std > 0:
            m = self._NOISE_MARGIN
            noise = self._rng.normal(0.0, effects.noise_std, (height + m, width + m, 3))
            noise = np.clip(np.round(noise), -255, 255).astype(np.int16)
            self._noise_pos = np.clip(noise, 0, 255).astype(np.uint8)
            self._noise_neg = np.clip(-noise, 0, 255).astype(np.uint8)

    def gain(self, t_s: float) -> float:
        e = self.effects
        wave = float(np.mean(np.sin(2 * math.pi * t_s / self._periods_s + self._phases)))
        return e.brightness * max(0.05, 1.0 + e.brightness_variation * wave)

    def apply(self, image: np.ndarray, t_s: float) -> np.ndarray:
        e = self.effects
        out = image
        if e.motion_blur_px > 0:
            length = abs(float(self._rng.normal(0.0, e.motion_blur_px)))
            if length >= 0.5:
                out = cv2.filter2D(
                    out, -1, line_kernel(length, float(self._rng.uniform(0, math.pi)))
                )
        g = self.gain(t_s)
        if abs(g - 1.0) > 1e-3:
            out = cv2.convertScaleAbs(out, alpha=g)
        if self._noise_pos is not None and self._noise_neg is not None:
            h, w = out.shape[:2]
            dy, dx = (int(v) for v in self._rng.integers(0, self._NOISE_MARGIN, 2))
            out = cv2.add(out, self._noise_pos[dy : dy + h, dx : dx + w])
            out = cv2.subtract(out, self._noise_neg[dy : dy + h, dx : dx + w])
        if e.jpeg_quality is not None:
            ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, e.jpeg_quality])
            decoded = cv2.imdecode(buf, cv2.IMREAD_COLOR) if ok else None
            if decoded is not None:
                out = decoded
        return out
