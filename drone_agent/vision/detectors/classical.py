"""Classical H detector: threshold, contours and the shape of the H. Baseline and fallback.

On an image pyramid (so a stroke is never wider than the threshold's window),
both polarities of a local-mean threshold give blobs; a blob is an H when its
outline fills 40–85 % of its hull and, turned upright and stretched onto a
canonical patch, overlaps an H template with IoU ≥ 0.66 (two uprights, one
crossbar, empty notches between them). An H seen obliquely (a pad off the
image centre: sheared, foreshortened) defeats the upright fit; when its hull
shows the H's two deep notches, the SSD's refinement (``oblique``) fits the
template by an affine map instead (both outlines' second moments whitened,
then the best rotation); the whole-frame detector does not (on a full frame
that fit finds H's in texture).
The centre is the blob's area centroid. The H covers about 0.6 of a pad's side,
so the box reported is the pad's (the H's oriented extent / 0.6), which is
what the SSD reports and what ``evaluate`` scores.

:func:`find_h` also refines an SSD box: the H nearest the box centre inside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np

from drone_agent.vision.detectors.base import Detection, Detector, check_frame
from drone_agent.vision.fisheye import FisheyeModel, densified

H_HEIGHT = 0.60  # of the pad side (drone_agent.sim.camera.designs)
Segmentation = Literal["local", "global"]
_CANON = (21, 30)  # (width, height) of the canonical H patch
H_TEMPLATE_OUTLINE = np.array(  # the H, 42 units wide and 60 tall
    [
        [0, 0],
        [11, 0],
        [11, 24.5],
        [31, 24.5],
        [31, 0],
        [42, 0],
        [42, 60],
        [31, 60],
        [31, 35.5],
        [11, 35.5],
        [11, 60],
        [0, 60],
    ],
    np.int32,
).reshape(-1, 1, 2)


def _template_mask() -> np.ndarray:
    mask = np.zeros(_CANON[::-1], np.uint8)
    pts = H_TEMPLATE_OUTLINE.reshape(-1, 2).astype(np.float64) * (
        _CANON[0] / 42.0,
        _CANON[1] / 60.0,
    )
    cv2.fillPoly(mask, [np.round(pts - 0.5).astype(np.int32)], 1)
    return mask


_TEMPLATE_MASK = _template_mask()


def _layout_iou(
    contour: np.ndarray, center: tuple[float, float], size: tuple[float, float], angle_deg: float
) -> float:
    """IoU of the blob, turned upright and stretched to the canonical patch, with the H template."""
    w, h = size
    if w > h:  # make the long side (the uprights) vertical
        w, h, angle_deg = h, w, angle_deg + 90.0
    a = math.radians(angle_deg)
    rot = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
    pts = (contour.reshape(-1, 2) - center) @ rot.T
    pts = pts * (_CANON[0] / w, _CANON[1] / h) + (_CANON[0] / 2, _CANON[1] / 2)
    mask = np.zeros(_CANON[::-1], np.uint8)
    cv2.fillPoly(mask, [np.round(pts - 0.5).astype(np.int32)], 1)
    inter = int(np.count_nonzero(mask & _TEMPLATE_MASK))
    union = int(np.count_nonzero(mask | _TEMPLATE_MASK))
    return inter / union if union else 0.0


@dataclass(frozen=True, slots=True)
class HBlob:
    center_px: tuple[float, float]
    pad_box_px: tuple[float, float, float, float]
    score: float
    height_px: float  # length of the H's uprights
    outline_px: np.ndarray  # (N, 2) the H's outline, float pixels of the searched image


def undistorted_centroid(outline_px: np.ndarray, model: FisheyeModel) -> tuple[float, float] | None:
    """The H's area centroid taken on the perspective (pinhole) image plane, back in fisheye pixels.

    A fisheye squeezes the side of the H farther from the image centre, which
    pulls the plain pixel centroid off the pad centre by a few pixels when the
    pad is large; in the pinhole plane the flat pad is only projectively
    distorted. None when the outline reaches past 80° off axis.
    """
    dense = densified(outline_px)
    rays = model.pixel_to_ray(dense[:, 0], dense[:, 1])
    if np.any(rays[:, 2] < 0.17):
        return None
    plane = (rays[:, :2] / rays[:, 2:]).astype(np.float32)
    m = cv2.moments(plane.reshape(-1, 1, 2))
    if abs(m["m00"]) < 1e-12:
        return None
    c = np.array([m["m10"] / m["m00"], m["m01"] / m["m00"], 1.0])
    col, row = model.ray_to_pixel(c / np.linalg.norm(c))
    return float(col), float(row)


def _moments(contour: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Area centroid (2,) and second-moment matrix (2, 2) of a closed outline."""
    m = cv2.moments(contour)
    if m["m00"] <= 0:
        return None
    cov = np.array([[m["mu20"], m["mu11"]], [m["mu11"], m["mu02"]]]) / m["m00"]
    return np.array([m["m10"], m["m01"]]) / m["m00"], cov


def _sqrtm(cov: np.ndarray, power: float) -> np.ndarray:
    vals, vecs = np.linalg.eigh(cov)
    return vecs @ np.diag(vals**power) @ vecs.T


_TEMPLATE_MOMENTS = _moments(H_TEMPLATE_OUTLINE.astype(np.float32))
assert _TEMPLATE_MOMENTS is not None
_TEMPLATE_CENTER, _TEMPLATE_SQRT = _TEMPLATE_MOMENTS[0], _sqrtm(_TEMPLATE_MOMENTS[1], 0.5)
_TO_CANON = np.array([_CANON[0] / 42.0, _CANON[1] / 60.0])


def _turn(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


# The fit's angles (every 12°, then 3° around the best) and each one's map from the whitened
# image to template units, transposed and stacked: computed once, not for each outline.
_COARSE_DEG = tuple(range(0, 180, 12))
_FINE_DEG = (-6, -3, 3, 6)
_FIT_DEG = tuple(range(-6, 180 + 6, 3))
_FIT_MAPS_T = np.stack([(_TEMPLATE_SQRT @ _turn(d)).T for d in _FIT_DEG])
_TEMPLATE_PIXELS = int(np.count_nonzero(_TEMPLATE_MASK))


def _template_ious(white: np.ndarray, degs: tuple[int, ...]) -> list[float]:
    """IoU with the H of the whitened outline (N, 2) turned by each of ``degs``, filled on the
    canonical patch."""
    maps = _FIT_MAPS_T[[(d - _FIT_DEG[0]) // 3 for d in degs]]
    polygons = np.round((white @ maps + _TEMPLATE_CENTER) * _TO_CANON - 0.5).astype(np.int32)
    out = []
    for polygon in polygons:
        mask = np.zeros(_CANON[::-1], np.uint8)
        cv2.fillPoly(mask, [polygon], 1)
        inter = int(np.count_nonzero(mask & _TEMPLATE_MASK))
        union = int(np.count_nonzero(mask)) + _TEMPLATE_PIXELS - inter
        out.append(inter / union if union else 0.0)
    return out


def _affine_layout(
    contour: np.ndarray, center: np.ndarray, cov: np.ndarray
) -> tuple[float, float, float]:
    """(IoU, uprights' length px, their angle °) of the best affine fit of the H template.

    A pad seen obliquely is a sheared, foreshortened H, which ``minAreaRect`` cannot turn
    upright. Whitening both outlines' second moments leaves only a rotation between them
    (an affine map of the template).
    """
    if np.linalg.eigvalsh(cov)[0] <= 1e-9:  # a degenerate (line-like) outline: nothing to fit
        return 0.0, 0.0, 0.0
    white = (contour.reshape(-1, 2) - center) @ _sqrtm(cov, -0.5)
    # The H repeats after 180°; the first of equal fits wins, the coarse one before the fine.
    coarse = _template_ious(white, _COARSE_DEG)
    best_coarse = int(np.argmax(coarse))
    deg = _COARSE_DEG[best_coarse]
    fine = _template_ious(white, tuple(deg + f for f in _FINE_DEG))
    fits = [(coarse[best_coarse], deg), *zip(fine, (deg + f for f in _FINE_DEG), strict=True)]
    iou, best = max(fits, key=lambda f: f[0])
    # The template's uprights (0, 60) back in the image: image = whitening^-1 · a^-1 · template.
    a = _FIT_MAPS_T[(best - _FIT_DEG[0]) // 3].T
    upright = _sqrtm(cov, 0.5) @ np.linalg.solve(a, np.array([0.0, 60.0]))
    return iou, float(np.hypot(*upright)), math.degrees(math.atan2(upright[1], upright[0]))


def _two_notches(contour: np.ndarray, hull: np.ndarray, hull_area: float) -> bool:
    """An H's hull has exactly two deep notches (above and below the crossbar)."""
    try:
        defects = cv2.convexityDefects(contour, hull)
    except cv2.error:  # a self-touching outline
        return False
    if defects is None:
        return False
    depth = defects.reshape(-1, 4)[:, 3] / 256.0
    return int(np.count_nonzero(depth > 0.2 * math.sqrt(hull_area))) == 2


def _is_h(
    contour: np.ndarray,
    min_area: float,
    oblique: bool = False,
    near: tuple[float, float, float] | None = None,
) -> tuple[float, tuple[float, float], float, float] | None:
    """(score, centroid, length, angle) when the contour looks like an H (``oblique``: affine fit too).

    ``near`` (x, y, radius): only a contour whose centroid lies within it, checked before its
    hull and the costly template fits.
    """
    if len(contour) < 8:
        return None
    area = cv2.contourArea(contour)
    if area < min_area:
        return None
    moments = _moments(contour)
    if moments is None:
        return None
    (cx, cy), cov = moments
    if near is not None and math.hypot(cx - near[0], cy - near[1]) > near[2]:
        return None
    hull = cv2.convexHull(contour, returnPoints=False)
    hull_area = cv2.contourArea(contour[hull[:, 0].astype(np.intp)])
    if hull_area <= 0:
        return None
    solidity = area / hull_area  # unchanged by the affine distortion of an oblique view
    if not 0.40 <= solidity <= 0.85:
        return None
    rect_center, (w, h), angle = cv2.minAreaRect(contour)
    length, breadth = max(w, h), min(w, h)
    layout = 0.0
    if breadth > 0 and 1.05 <= length / breadth <= 2.5:
        layout = _layout_iou(contour, (rect_center[0], rect_center[1]), (w, h), angle)
        if w < h:
            angle += 90.0  # the angle of the long side (the uprights)
    if oblique and layout < 0.66 and _two_notches(contour, hull, hull_area):
        layout, length, angle = _affine_layout(contour, np.array([cx, cy]), cov)
        layout -= 0.02  # the freer fit finds some overlap in anything: ask a little more of it
    if layout < 0.66:
        return None
    score = float(np.clip(0.3 + (layout - 0.66) / 0.26 * 0.7, 0.0, 1.0))
    return score, (float(cx), float(cy)), length, angle


def find_h(
    gray: np.ndarray,
    min_side_px: float = 10.0,
    levels: int = 4,
    oblique: bool = False,
    near: tuple[float, float, float] | None = None,
    segmentation: Segmentation = "local",
) -> list[HBlob]:
    """All H blobs of a grayscale image, best first, in its pixel coordinates.

    ``oblique`` also fits the template by an affine map: for a crop known to hold a pad (the
    SSD's refinement). On a whole frame it finds H's in hundreds of texture blobs.
    ``near`` (x, y, radius px): only the H's centred within it (the rest cost the fits for nothing).
    ``segmentation``: "local", both polarities of a local-mean threshold; "global", of one Otsu
    threshold of the image's central half, for a crop centred on a pad. There the pad's sheet and
    its H fill the centre, so one threshold splits them even where the local one cannot: an H of
    low contrast (under its 15 grey levels), or strokes wider than its window, whose outline it
    breaks up or joins to a shadow.
    """
    found: list[HBlob] = []
    img = gray
    scale = 1.0
    for _ in range(levels):
        if min(img.shape[:2]) < 32:
            break
        min_area = max(30.0, (min_side_px / scale) ** 2 * 0.15)
        level_near = (
            None
            if near is None
            else ((near[0] + 0.5) / scale - 0.5, (near[1] + 0.5) / scale - 0.5, near[2] / scale)
        )
        for mask in _masks(img, segmentation):
            contours, _ = cv2.findContours(mask, cv2.RETR_LIST, cv2.CHAIN_APPROX_SIMPLE)
            for cnt in contours:
                res = _is_h(cnt, min_area=min_area, oblique=oblique, near=level_near)
                if res is None:
                    continue
                score, (cx, cy), length, angle = res
                side = length / H_HEIGHT / 2.0
                corners = cv2.boxPoints(((cx, cy), (2 * side, 2 * side), angle))
                x0, y0 = corners.min(axis=0)
                x1, y1 = corners.max(axis=0)
                s = scale
                # Ties go to the finer level, whose centroid is more precise.
                score -= 0.001 * math.log2(s)
                outline = (cnt.reshape(-1, 2).astype(np.float64) + 0.5) * s - 0.5
                found.append(
                    HBlob(
                        ((cx + 0.5) * s - 0.5, (cy + 0.5) * s - 0.5),
                        (x0 * s, y0 * s, x1 * s, y1 * s),
                        score,
                        length * s,
                        outline,
                    )
                )
        img = cv2.pyrDown(img)
        scale *= 2.0
    return _dedupe(found)


def _masks(img: np.ndarray, segmentation: Segmentation) -> list[np.ndarray]:
    """Both polarities of the image's threshold (``find_h``'s ``segmentation``)."""
    if segmentation == "local":
        return [  # pads are painted for contrast; textures are not
            cv2.adaptiveThreshold(img, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY, 31, -15),
            cv2.adaptiveThreshold(
                img, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, 31, 15
            ),
        ]
    h, w = img.shape[:2]
    centre = np.ascontiguousarray(img[h // 4 : h - h // 4, w // 4 : w - w // 4])
    t, _ = cv2.threshold(centre, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    return [cv2.threshold(img, t, 255, p)[1] for p in (cv2.THRESH_BINARY, cv2.THRESH_BINARY_INV)]


def _dedupe(blobs: list[HBlob]) -> list[HBlob]:
    """One blob per H: keep the best of those whose centres are within a quarter of its size."""
    blobs = sorted(blobs, key=lambda b: -b.score)
    kept: list[HBlob] = []
    for b in blobs:
        if all(
            math.dist(b.center_px, k.center_px) > 0.25 * max(b.height_px, k.height_px) for k in kept
        ):
            kept.append(b)
    return kept


class ClassicalDetector(Detector):
    name = "classical"

    def __init__(self, min_score: float = 0.3, lens: FisheyeModel | None = None) -> None:
        self.min_score = min_score
        self.lens = lens  # when given, centres are taken on the undistorted plane

    def detect(self, image_bgr: np.ndarray) -> list[Detection]:
        check_frame(image_bgr)
        gray = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY)
        h, w = gray.shape
        out = []
        for b in find_h(gray):
            if b.score < self.min_score:
                continue
            x0, y0, x1, y1 = b.pad_box_px
            box = (max(0.0, x0), max(0.0, y0), min(w - 1.0, x1), min(h - 1.0, y1))
            center = (
                undistorted_centroid(b.outline_px, self.lens) if self.lens is not None else None
            ) or b.center_px
            out.append(
                Detection(
                    box_px=box,
                    center_px=center,
                    score=b.score,
                    outline_px=b.outline_px,
                    source="classical",
                )
            )
        return out
