"""Procedural surface textures: ground, roofs and walls, all from a seed.

Textures are BGR uint8 images with a known texel size in metres. Ground tiles
repeat (the renderer samples them with wrap-around), so their noise is made
periodic by building it from wrapped, smoothly upsampled random grids.
"""

from __future__ import annotations

import cv2
import numpy as np

GROUND_KINDS = ("grass", "asphalt", "concrete", "gravel", "dirt", "pavers")
ROOF_KINDS = ("membrane", "concrete", "gravel", "painted", "tar")

_BASE_COLORS: dict[str, tuple[tuple[int, int, int], float]] = {  # BGR, noise amplitude
    "grass": ((50, 120, 70), 40.0),
    "asphalt": ((70, 72, 75), 25.0),
    "concrete": ((165, 170, 172), 22.0),
    "gravel": ((120, 128, 135), 55.0),
    "dirt": ((70, 105, 140), 35.0),
    "pavers": ((120, 135, 160), 25.0),
    "membrane": ((205, 208, 210), 18.0),
    "painted": ((110, 140, 90), 20.0),
    "tar": ((45, 45, 48), 20.0),
}


def periodic_noise(
    rng: np.random.Generator, size_px: int, octaves: tuple[int, ...] = (4, 16, 64, 256)
) -> np.ndarray:
    """Zero-mean, unit-ish fractal noise on a ``size_px`` square torus, float32."""
    out = np.zeros((size_px, size_px), np.float32)
    amp = 0.35  # coarse blotches weak, fine grain strong: how concrete and grass look from 10 m
    for cells in octaves:
        cells = min(cells, size_px)
        grid = rng.standard_normal((cells, cells)).astype(np.float32)
        # Pad with the wrapped border so the cubic upsampling tiles seamlessly; coarse octaves
        # are upsampled to 32 px per cell only, then linearly (they are smooth at that point).
        target = min(size_px, cells * 32)
        padded = np.pad(grid, 2, mode="wrap")
        scale = target / cells
        big = cv2.resize(
            padded, (int(round((cells + 4) * scale)),) * 2, interpolation=cv2.INTER_CUBIC
        )
        off = int(round(2 * scale))
        layer = big[off : off + target, off : off + target]
        if target != size_px:
            layer = cv2.resize(layer, (size_px, size_px), interpolation=cv2.INTER_LINEAR)
        out += amp * layer
        amp = min(1.0, amp * 1.6)
    out /= max(float(out.std()), 1e-6)
    return out


def _colorize(
    rng: np.random.Generator, noise: np.ndarray, base: tuple[int, int, int], amplitude: float
) -> np.ndarray:
    jitter = rng.uniform(0.75, 1.25) * rng.uniform(0.93, 1.07, 3) * np.array(base, np.float32)
    tint = rng.uniform(0.85, 1.15, 3).astype(np.float32)  # mostly luminance noise, as real surfaces
    zero = np.zeros_like(noise)
    channels = [
        cv2.addWeighted(noise, amplitude * float(t), zero, 0.0, float(j), dtype=cv2.CV_8U)
        for j, t in zip(jitter, tint, strict=True)
    ]
    return cv2.merge(channels)


def _joints(
    img: np.ndarray,
    spacing_px: int,
    color: tuple[int, int, int],
    thick: int,
    offset_rows: bool = False,
) -> None:
    n = img.shape[0]
    for i, y in enumerate(range(0, n, spacing_px)):
        cv2.line(img, (0, y), (n, y), color, thick)
        shift = spacing_px // 2 if offset_rows and i % 2 else 0
        for x in range(shift, n + spacing_px, spacing_px * (2 if offset_rows else 1)):
            cv2.line(img, (x, y), (x, min(n, y + spacing_px)), color, thick)


def surface_texture(
    kind: str, rng: np.random.Generator, size_px: int, texel_m: float
) -> np.ndarray:
    """A tileable BGR texture of a surface kind (see ``GROUND_KINDS`` and ``ROOF_KINDS``)."""
    if kind not in _BASE_COLORS:
        raise ValueError(f"unknown surface {kind!r}")
    base, amplitude = _BASE_COLORS[kind]
    fine = (4, 16, 64, 256, 512) if kind in ("gravel", "asphalt", "tar") else (4, 16, 64, 256)
    img = _colorize(rng, periodic_noise(rng, size_px, fine), base, amplitude)
    dark = tuple(int(v * 0.7) for v in base)
    thick = max(1, int(round(0.01 / texel_m)))
    if kind == "concrete":
        _joints(img, max(4, int(round(rng.uniform(1.5, 3.0) / texel_m))), dark, thick)  # type: ignore[arg-type]
    elif kind == "pavers":
        _joints(img, max(4, int(round(0.2 / texel_m))), dark, thick, offset_rows=True)  # type: ignore[arg-type]
    elif kind == "membrane":
        _joints(img, max(4, int(round(rng.uniform(1.0, 2.0) / texel_m))), dark, thick)  # type: ignore[arg-type]
    # Stains and patches break up the repetition of the tile: one shading map, blurred once.
    shade = np.zeros(img.shape[:2], np.float32)
    for _ in range(int(rng.integers(2, 8))):
        c = tuple(int(v) for v in rng.integers(0, size_px, 2))
        axes = tuple(int(v) for v in rng.integers(size_px // 40 + 1, size_px // 8 + 2, 2))
        cv2.ellipse(
            shade, c, axes, float(rng.uniform(0, 180)), 0, 360, float(rng.uniform(-0.25, 0.2)), -1
        )
    small = cv2.resize(shade, (size_px // 4, size_px // 4), interpolation=cv2.INTER_AREA)
    shade = (
        cv2.resize(cv2.GaussianBlur(small, (0, 0), max(1.0, size_px / 800)), (size_px, size_px))
        + 1.0
    )
    img = cv2.convertScaleAbs(img.astype(np.float32) * shade[..., None])
    return img


def roof_texture(
    tile: np.ndarray, rng: np.random.Generator, length_m: float, width_m: float, texel_m: float
) -> np.ndarray:
    """A roof of ``length_m`` (columns) × ``width_m`` (rows) tiled from a surface texture, with its parapet, BGR."""
    cols = max(8, int(round(length_m / texel_m)))
    rows = max(8, int(round(width_m / texel_m)))
    th, tw = tile.shape[:2]
    img = np.tile(tile, (rows // th + 1, cols // tw + 1, 1))[:rows, :cols].copy()
    parapet = max(2, int(round(rng.uniform(0.15, 0.35) / texel_m)))
    base = np.array(cv2.mean(tile)[:3])
    edge_color = tuple(int(v) for v in np.clip(base * rng.uniform(0.5, 1.3), 0, 255))
    cv2.rectangle(img, (0, 0), (cols - 1, rows - 1), edge_color, parapet)
    return img


def wall_texture(
    rng: np.random.Generator, length_m: float, height_m: float, texel_m: float
) -> np.ndarray:
    """A facade: plaster colour, a vertical shading gradient and rows of windows, BGR."""
    cols = max(4, int(round(length_m / texel_m)))
    rows = max(4, int(round(height_m / texel_m)))
    base = rng.integers(90, 200) * rng.uniform(0.8, 1.2, 3).astype(np.float32)
    grad = np.linspace(1.0, 0.7, rows, dtype=np.float32)[:, None, None]
    img = np.clip(base[None, None, :] * grad * np.ones((1, cols, 1), np.float32), 0, 255).astype(
        np.uint8
    )
    floor_m = 3.0
    for k in range(int(height_m // floor_m)):
        y0 = int((k * floor_m + 1.0) / texel_m)
        y1 = int((k * floor_m + 2.2) / texel_m)
        for x in np.arange(0.8, length_m - 1.0, 2.5):
            cv2.rectangle(
                img, (int(x / texel_m), y0), (int((x + 1.2) / texel_m), y1), (70, 60, 50), -1
            )
    return img
