"""Landing-pad designs (the H markers operators print) and marker-like distractors.

Every design is drawn into a square BGRA texture whose side is the pad's side
(``size_m``): column ``x`` runs along the pad's *right* axis, row ``y`` along
its *back* axis, so row 0 is the edge the pad's heading points to (the way the
H's uprights run). Alpha is 255 where paint is, 0 where the surface beneath
shows through (a bare H or a painted circle leaves the roof visible around it).
The colour is premultiplied by alpha (drawn on black, then averaged), and so
are its mip levels: the renderer adds it over the surface's (1 - alpha).

World files name a design with a string: ``h_bare``, ``h_square``, ``h_circle``
or ``h_polygon`` (an octagon), optionally followed by ``_inverse`` (a dark H
on a light pad instead of a light H on a dark one), ``_border`` (a ring or
frame line) and ``_deco`` (corner ticks and a dashed ring): e.g.
``h_circle_inverse_border``. The H is always centred and always 0.60 of the
pad high unless a design says otherwise, so the pad's centre is the H's centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np

Color = tuple[int, int, int]

SHAPES = ("none", "square", "circle", "polygon")
DISTRACTOR_KINDS = (
    "ring",
    "disc",
    "cross",
    "x",
    "t",
    "bars",
    "ladder",
    "letter",
    "grid",
    "box",
    "arrow",
    "circle_plain",
)
_LETTERS = "AEFKMNTUXZ0123456789"
# The letters a detector most easily takes for an H (two uprights joined): a verifier's
# training can draw more of them (SceneSampler's ``confusables``).
CONFUSABLE_LETTERS = "MNUW"
CONFUSABLE_KINDS = ("letter", "ladder", "bars", "cross")


@dataclass(frozen=True)
class MarkerDesign:
    """One printed H pad. Fractions are of the pad side."""

    shape: str = "square"  # none | square | circle | polygon
    sides: int = 8  # polygon only
    light_on_dark: bool = True  # light H on a dark pad (False: dark H on a light pad)
    border: bool = False
    decorations: bool = False
    h_height: float = 0.60
    h_width: float = 0.42
    h_stroke: float = 0.11
    h_color: Color = (235, 235, 235)
    pad_color: Color = (60, 62, 58)
    rotation_deg: float = 0.0  # polygon rotation; the H stays aligned with the pad

    @classmethod
    def named(cls, name: str) -> MarkerDesign:
        """Parse a world-file design name (see the module docstring)."""
        parts = name.strip().lower().split("_")
        if len(parts) < 2 or parts[0] != "h":
            raise ValueError(
                f"unknown marker design {name!r}: names look like h_square, h_circle_inverse"
            )
        shape = {"bare": "none", "square": "square", "circle": "circle", "polygon": "polygon"}.get(
            parts[1]
        )
        if shape is None:
            raise ValueError(
                f"unknown marker design {name!r}: shape must be bare, square, circle or polygon"
            )
        flags = set(parts[2:])
        unknown = flags - {"inverse", "border", "deco"}
        if unknown:
            raise ValueError(f"unknown marker design {name!r}: unknown options {sorted(unknown)}")
        inverse = "inverse" in flags
        light, dark = (235, 235, 235), (60, 62, 58)
        return cls(
            shape=shape,
            light_on_dark=not inverse,
            border="border" in flags,
            decorations="deco" in flags,
            h_color=dark if inverse else light,
            pad_color=light if inverse else dark,
        )

    def blends_into(self, surface_luminance: float) -> bool:
        """A bare H is paint on the surface, and nobody paints it the surface's colour: true when
        this one's H is nearer the surface's mean luminance than the other paint is, so that the
        other polarity (:meth:`inverted`) is the pad an operator would paint there. A light H on a
        membrane roof (208 against 235) is invisible once the exposure clips, to any detector.
        Pads with a background of their own never blend in."""
        if self.shape != "none":
            return False
        h, other = float(np.mean(self.h_color)), float(np.mean(self.pad_color))
        return abs(surface_luminance - h) < abs(surface_luminance - other)

    def inverted(self) -> MarkerDesign:
        """The same pad painted in the other polarity (a dark H for a light one)."""
        return replace(
            self,
            light_on_dark=not self.light_on_dark,
            h_color=self.pad_color,
            pad_color=self.h_color,
        )

    @classmethod
    def random(cls, rng: np.random.Generator) -> MarkerDesign:
        """A plausible pad as an operator might print it (training data)."""
        light_on_dark = bool(rng.random() < 0.5)
        light = tuple(int(v) for v in rng.integers(200, 256, 3))
        dark_base = rng.integers(20, 110)
        tint = rng.integers(-25, 26, 3)
        dark = tuple(int(np.clip(dark_base + t, 0, 255)) for t in tint)
        if rng.random() < 0.25:  # coloured pads: red, blue, yellow, green
            dark = tuple(
                int(v)
                for v in rng.choice([(40, 40, 180), (150, 80, 30), (30, 170, 210), (50, 120, 40)])
            )
        return cls(
            shape=str(rng.choice(SHAPES, p=[0.2, 0.35, 0.3, 0.15])),
            sides=int(rng.integers(5, 9)),
            light_on_dark=light_on_dark,
            border=bool(rng.random() < 0.5),
            decorations=bool(rng.random() < 0.3),
            h_height=float(rng.uniform(0.52, 0.66)),
            h_width=float(rng.uniform(0.36, 0.48)),
            h_stroke=float(rng.uniform(0.08, 0.13)),
            h_color=light if light_on_dark else dark,  # type: ignore[arg-type]
            pad_color=dark if light_on_dark else light,  # type: ignore[arg-type]
            rotation_deg=float(rng.uniform(0, 360)),
        )


def mean_luminance(bgr: np.ndarray) -> float:
    """A surface's mean grey level, to set a pad's paint against (:meth:`MarkerDesign.blends_into`)."""
    return float(cv2.cvtColor(np.ascontiguousarray(bgr[..., :3]), cv2.COLOR_BGR2GRAY).mean())


def _canvas(size_px: int, supersample: int) -> tuple[np.ndarray, np.ndarray, int]:
    n = size_px * supersample
    return np.zeros((n, n, 3), np.uint8), np.zeros((n, n), np.uint8), n


def _finish(bgr: np.ndarray, alpha: np.ndarray, size_px: int) -> np.ndarray:
    """Downsample a supersampled drawing into an anti-aliased BGRA texture."""
    out = np.dstack([bgr, alpha])
    return cv2.resize(out, (size_px, size_px), interpolation=cv2.INTER_AREA)


def _shape_points(
    shape: str, n: int, sides: int, rotation_deg: float, scale: float = 0.5
) -> np.ndarray:
    c = n / 2.0
    if shape == "square":
        r = scale * n
        return np.array(
            [[c - r, c - r], [c + r, c - r], [c + r, c + r], [c - r, c + r]], np.float64
        )
    angles = np.radians(rotation_deg) + np.arange(sides) * 2 * math.pi / sides
    r = scale * n
    return np.stack([c + r * np.cos(angles), c + r * np.sin(angles)], axis=1)


def _fill_shape(
    img: np.ndarray,
    shape: str,
    n: int,
    sides: int,
    rot: float,
    color: int | Color,
    scale: float = 0.5,
) -> None:
    c = n // 2
    if shape == "circle":
        cv2.circle(img, (c, c), int(scale * n), color, -1, cv2.LINE_AA)
    else:
        pts = _shape_points(shape, n, sides, rot, scale).round().astype(np.int32)
        cv2.fillPoly(img, [pts], color, cv2.LINE_AA)


def _outline_shape(
    img: np.ndarray,
    shape: str,
    n: int,
    sides: int,
    rot: float,
    color: Color,
    scale: float,
    thick: int,
) -> None:
    c = n // 2
    if shape == "circle":
        cv2.circle(img, (c, c), int(scale * n), color, thick, cv2.LINE_AA)
    else:
        pts = _shape_points(shape, n, sides, rot, scale).round().astype(np.int32)
        cv2.polylines(img, [pts], True, color, thick, cv2.LINE_AA)


def _draw_h(img: np.ndarray, alpha: np.ndarray | None, n: int, d: MarkerDesign) -> None:
    c = n / 2.0
    hh, hw, st = d.h_height * n / 2, d.h_width * n / 2, d.h_stroke * n
    rects = [
        (c - hw, c - hh, c - hw + st, c + hh),  # left upright
        (c + hw - st, c - hh, c + hw, c + hh),  # right upright
        (c - hw, c - st / 2, c + hw, c + st / 2),  # crossbar
    ]
    for x0, y0, x1, y1 in rects:
        p0, p1 = (round(x0), round(y0)), (round(x1), round(y1))
        cv2.rectangle(img, p0, p1, d.h_color, -1)
        if alpha is not None:
            cv2.rectangle(alpha, p0, p1, 255, -1)


def marker_texture(design: MarkerDesign, size_px: int = 1024, supersample: int = 2) -> np.ndarray:
    """BGRA texture of a pad design, ``size_px`` square, anti-aliased."""
    img, alpha, n = _canvas(size_px, supersample)
    if design.shape != "none":
        _fill_shape(img, design.shape, n, design.sides, design.rotation_deg, design.pad_color)
        _fill_shape(alpha, design.shape, n, design.sides, design.rotation_deg, 255)
        if design.border:
            _outline_shape(
                img,
                design.shape,
                n,
                design.sides,
                design.rotation_deg,
                design.h_color,
                0.44,
                max(2, n // 45),
            )
        if design.decorations:
            _decorate(img, n, design)
        _draw_h(img, None, n, design)
    else:
        _draw_h(img, alpha, n, design)
        if design.border:  # a painted ring around a bare H
            _outline_shape(img, "circle", n, 8, 0, design.h_color, 0.46, max(2, n // 40))
            _outline_shape(alpha, "circle", n, 8, 0, (255, 255, 255), 0.46, max(2, n // 40))
    return _finish(img, alpha, size_px)


def _decorate(img: np.ndarray, n: int, d: MarkerDesign) -> None:
    """Corner ticks and a dashed ring, in the H's colour."""
    c = n // 2
    thick = max(2, n // 80)
    for k in range(24):
        if k % 2 == 0:
            a0, a1 = k * 15, k * 15 + 12
            cv2.ellipse(
                img,
                (c, c),
                (int(0.39 * n), int(0.39 * n)),
                0,
                a0,
                a1,
                d.h_color,
                thick,
                cv2.LINE_AA,
            )
    if d.shape == "square":
        m, L = int(0.06 * n), int(0.08 * n)
        for sx, sy in ((1, 1), (-1, 1), (1, -1), (-1, -1)):
            x0 = m if sx > 0 else n - m
            y0 = m if sy > 0 else n - m
            cv2.line(img, (x0, y0), (x0 + sx * L, y0), d.h_color, thick, cv2.LINE_AA)
            cv2.line(img, (x0, y0), (x0, y0 + sy * L), d.h_color, thick, cv2.LINE_AA)


def _rect(im: np.ndarray, n: int, x0: float, y0: float, x1: float, y1: float, col: object) -> None:
    cv2.rectangle(im, (int(x0 * n), int(y0 * n)), (int(x1 * n), int(y1 * n)), col, -1)  # type: ignore[call-overload]


def _draw_symbol(kind: str, im: np.ndarray, col: object, n: int, st: float, letter: str) -> None:
    """Draw one distractor symbol; ``st`` is the stroke as a fraction of the side."""
    c = n // 2
    w = int(st * n)
    h = st / 2
    if kind == "ring":
        cv2.circle(im, (c, c), int(0.35 * n), col, w, cv2.LINE_AA)  # type: ignore[call-overload]
    elif kind == "disc":
        cv2.circle(im, (c, c), int(0.3 * n), col, -1, cv2.LINE_AA)  # type: ignore[call-overload]
    elif kind == "circle_plain":  # a helipad circle without its H
        cv2.circle(im, (c, c), int(0.42 * n), col, max(1, w // 2), cv2.LINE_AA)  # type: ignore[call-overload]
        cv2.circle(im, (c, c), int(0.1 * n), col, -1, cv2.LINE_AA)  # type: ignore[call-overload]
    elif kind == "cross":
        _rect(im, n, 0.5 - h, 0.2, 0.5 + h, 0.8, col)
        _rect(im, n, 0.2, 0.5 - h, 0.8, 0.5 + h, col)
    elif kind == "x":
        cv2.line(im, (int(0.22 * n),) * 2, (int(0.78 * n),) * 2, col, w, cv2.LINE_AA)  # type: ignore[call-overload]
        cv2.line(
            im, (int(0.22 * n), int(0.78 * n)), (int(0.78 * n), int(0.22 * n)), col, w, cv2.LINE_AA
        )  # type: ignore[call-overload]
    elif kind == "t":
        _rect(im, n, 0.25, 0.22, 0.75, 0.22 + st, col)
        _rect(im, n, 0.5 - h, 0.22, 0.5 + h, 0.78, col)
    elif kind == "bars":  # an H without its crossbar
        _rect(im, n, 0.3, 0.2, 0.3 + st, 0.8, col)
        _rect(im, n, 0.7 - st, 0.2, 0.7, 0.8, col)
    elif kind == "ladder":
        _rect(im, n, 0.3, 0.1, 0.3 + h, 0.9, col)
        _rect(im, n, 0.7 - h, 0.1, 0.7, 0.9, col)
        for y in np.linspace(0.2, 0.8, 4):
            _rect(im, n, 0.3, y, 0.7, y + st / 3, col)
    elif kind == "letter":
        scale, thick = n / 45.0, max(2, n // 18)
        (tw, th), _ = cv2.getTextSize(letter, cv2.FONT_HERSHEY_SIMPLEX, scale, thick)
        cv2.putText(
            im,
            letter,
            (c - tw // 2, c + th // 2),
            cv2.FONT_HERSHEY_SIMPLEX,
            scale,
            col,
            thick,
            cv2.LINE_AA,
        )  # type: ignore[call-overload]
    elif kind == "arrow":
        pts = (
            np.array(
                [
                    [0.5, 0.15],
                    [0.8, 0.45],
                    [0.6, 0.45],
                    [0.6, 0.85],
                    [0.4, 0.85],
                    [0.4, 0.45],
                    [0.2, 0.45],
                ]
            )
            * n
        )
        cv2.fillPoly(im, [pts.round().astype(np.int32)], col, cv2.LINE_AA)  # type: ignore[call-overload]


def distractor_texture(
    kind: str,
    rng: np.random.Generator,
    size_px: int = 512,
    supersample: int = 2,
    letters: str = _LETTERS,
) -> np.ndarray:
    """BGRA texture of a marker-like object that is not an H pad (hard negatives)."""
    if kind not in DISTRACTOR_KINDS:
        raise ValueError(f"unknown distractor {kind!r}")
    img, alpha, n = _canvas(size_px, supersample)
    light = rng.random() < 0.6
    lo, hi = (170, 256) if light else (10, 90)
    fg: Color = (int(rng.integers(lo, hi)), int(rng.integers(lo, hi)), int(rng.integers(lo, hi)))
    if kind == "grid":  # a solar panel
        _rect(img, n, 0.05, 0.2, 0.95, 0.8, tuple(int(v) for v in rng.integers(40, 90, 3)))
        _rect(alpha, n, 0.05, 0.2, 0.95, 0.8, 255)
        for x in np.linspace(0.05, 0.95, 7):
            cv2.line(
                img,
                (int(x * n), int(0.2 * n)),
                (int(x * n), int(0.8 * n)),
                (200, 200, 200),
                max(1, n // 200),
            )
        for y in np.linspace(0.2, 0.8, 4):
            cv2.line(
                img,
                (int(0.05 * n), int(y * n)),
                (int(0.95 * n), int(y * n)),
                (200, 200, 200),
                max(1, n // 200),
            )
    elif kind == "box":  # an air-conditioning unit or a skylight
        col = tuple(int(v) for v in rng.integers(120, 230, 3))
        _rect(img, n, 0.15, 0.25, 0.85, 0.75, col)
        _rect(alpha, n, 0.15, 0.25, 0.85, 0.75, 255)
        cv2.circle(
            img, (int(0.35 * n), n // 2), int(0.15 * n), tuple(v // 2 for v in col), -1, cv2.LINE_AA
        )
    else:
        if rng.random() < 0.5:  # on a plate, as pads are
            shape = str(rng.choice(["square", "circle", "polygon"]))
            plate: Color = (255 - fg[0], 255 - fg[1], 255 - fg[2])
            _fill_shape(img, shape, n, 6, 0, plate)
            _fill_shape(alpha, shape, n, 6, 0, 255)
        letter = str(rng.choice(list(letters)))
        st = float(rng.uniform(0.08, 0.14))
        _draw_symbol(kind, img, fg, n, st, letter)
        _draw_symbol(kind, alpha, 255, n, st, letter)
    return _finish(img, alpha, size_px)


def texture_pyramid(texture: np.ndarray, min_px: int = 16) -> list[np.ndarray]:
    """Mip levels of a texture: full size, then halves down to ``min_px``."""
    levels = [texture]
    while min(levels[-1].shape[:2]) // 2 >= min_px:
        levels.append(cv2.pyrDown(levels[-1]))
    return levels
