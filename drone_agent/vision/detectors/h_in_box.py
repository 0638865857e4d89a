"""The H inside an SSD box: its outline and centroid, found on the box's crop.

``refine_center`` gives a verified box the H's area centroid, far more precise
than a regression on a 300-pixel view, and the outline that confirms the box
at the operating point. ``classical_h_near`` is the classical detector's
second opinion on a proposal the verifier doubts. Both cut the box with a
margin and scale it so the H is a size :func:`~drone_agent.vision.detectors.classical.find_h`
segments well.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from drone_agent.vision.detectors.classical import find_h, undistorted_centroid
from drone_agent.vision.fisheye import FisheyeModel

REFINE_MAX_SIDE_PX = 160.0  # a larger pad box is shrunk to this before the H fit
# The H's height in a pad's box, as a fraction of the box's longer side. A drawn pad's H is 0.6
# of its box; a printed sheet's box can be the whole sheet turned 45° (1.4 × its side) around
# an H of 40-60 % of the sheet: down to 0.28 of the box (realset/px4_pads' sheets).
H_IN_BOX = (0.21, 0.96)


def classical_h_near(
    gray: np.ndarray, box: np.ndarray
) -> tuple[float, tuple[float, float], np.ndarray] | None:
    """The best upright-fitted H (score, centroid, outline in frame pixels) centred within a
    quarter of a proposal box's side of its centre, searched on the box with a margin, or None."""
    x0, y0, x1, y1 = (float(v) for v in box)
    side = max(x1 - x0, y1 - y0, 8.0)
    cut = _scaled_crop(gray, (x0, y0, x1, y1), 0.3, 16)
    if cut is None:
        return None
    crop, cx0, cy0, up = cut
    guess = (((x0 + x1) / 2 - cx0 + 0.5) * up - 0.5, ((y0 + y1) / 2 - cy0 + 0.5) * up - 0.5)
    near = (guess[0], guess[1], 0.25 * side * up)
    blobs = find_h(crop, min_side_px=0.15 * side * up, near=near)
    if not blobs:
        return None
    b = blobs[0]  # best first
    center = ((b.center_px[0] + 0.5) / up - 0.5 + cx0, (b.center_px[1] + 0.5) / up - 0.5 + cy0)
    return b.score, center, (b.outline_px + 0.5) / up - 0.5 + (cx0, cy0)


def _scaled_crop(
    gray: np.ndarray, box: tuple[float, float, float, float], margin: float, least_px: int
) -> tuple[np.ndarray, int, int, float] | None:
    """A box's crop with ``margin`` × its side around it, scaled for the H fit: the crop, its
    origin in the frame and the scale; None when under ``least_px`` on a side."""
    x0, y0, x1, y1 = box
    side = max(x1 - x0, y1 - y0, 8.0)
    m = margin * side
    h, w = gray.shape
    cx0, cy0 = max(0, int(x0 - m)), max(0, int(y0 - m))
    cx1, cy1 = min(w, int(math.ceil(x1 + m))), min(h, int(math.ceil(y1 + m)))
    if cx1 - cx0 < least_px or cy1 - cy0 < least_px:
        return None
    crop = gray[cy0:cy1, cx0:cx1]
    # Upsample small pads so the H's strokes survive thresholding; shrink large ones to where
    # find_h's finest level already sees the H whole (its adaptive threshold's 31-px window
    # fails inside a close pad's wide strokes, so the full-resolution levels only cost time).
    up = 2.0 if side < 60 else min(1.0, REFINE_MAX_SIDE_PX / side)
    if up != 1.0:  # given fx and fy, OpenCV maps coordinates by exactly these factors
        area = cv2.INTER_AREA if up < 1.0 else cv2.INTER_LINEAR
        crop = cv2.resize(crop, None, fx=up, fy=up, interpolation=area)
    return crop, cx0, cy0, up


def refine_center(
    gray: np.ndarray,
    box: tuple[float, float, float, float],
    guess: tuple[float, float],
    lens: FisheyeModel | None = None,
) -> tuple[tuple[float, float], np.ndarray] | None:
    """The H's area centroid inside a pad box (on the undistorted plane with ``lens``) and its
    outline (N, 2) in the frame's pixels, or None."""
    x0, y0, x1, y1 = box
    side = max(x1 - x0, y1 - y0, 8.0)
    cut = _scaled_crop(gray, box, 0.15, 8)
    if cut is None:
        return None
    crop, cx0, cy0, up = cut
    best: tuple[float, tuple[float, float], np.ndarray] | None = None
    # Centroids further than 0.35 side from the guess are dropped below; the search stops at
    # 0.5 side, which leaves room for the undistorted centroid's shift.
    near = ((guess[0] - cx0 + 0.5) * up - 0.5, (guess[1] - cy0 + 0.5) * up - 0.5, 0.5 * side * up)
    least_h, most_h = H_IN_BOX
    # Otsu's threshold only where the local one finds no H: most crops need no second look.
    for segmentation in ("local", "global"):
        for blob in find_h(
            crop, min_side_px=0.15 * side * up, oblique=True, near=near, segmentation=segmentation
        ):
            c = (
                (blob.center_px[0] + 0.5) / up - 0.5 + cx0,
                (blob.center_px[1] + 0.5) / up - 0.5 + cy0,
            )
            outline = (blob.outline_px + 0.5) / up - 0.5 + (cx0, cy0)
            if lens is not None:
                c = undistorted_centroid(outline, lens) or c
            if not least_h * side <= blob.height_px / up <= most_h * side:
                continue
            d = math.dist(c, guess)
            if d > 0.35 * side:
                continue
            rank = d - 5.0 * blob.score
            if best is None or rank < best[0]:
                best = (rank, c, outline)
        if best is not None:
            return best[1], best[2]
    return None
