"""Scoring one frame's detections against its labelled pads, two ways.

By the box (IoU ≥ 0.5 with a pad's box: what AP@0.5 measures) and by the centre,
as the landing uses a detection: a hit when the detection's centre lies within
``center_fraction`` (0.2) × the pad's larger side of the pad's centre. The
landing only ever geolocates the centre, and a label that boxes the whole sheet
or ring around an H can miss IoU 0.5 with a detector's pad box while the centre
is right; the centre scoring counts that detection as the hit it is for the lander.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from drone_agent.vision.anchors import iou_matrix
from drone_agent.vision.detectors import Detection

CENTER_FRACTION = 0.2


@dataclass(frozen=True)
class LabelledFrame:
    image: np.ndarray
    boxes: np.ndarray  # (K, 4) px
    centers: np.ndarray  # (K, 2) px
    ignore: np.ndarray  # (J, 4) px
    band: str


def average_precision(scores: list[float], hits: list[bool], pads: int) -> float:
    """VOC all-point average precision of the precision/recall curve."""
    if pads == 0:
        return float("nan")
    order = np.argsort(-np.array(scores, float), kind="stable")
    ranked = np.array(hits, bool)[order] if hits else np.zeros(0, bool)
    tp = np.cumsum(ranked)
    fp = np.cumsum(~ranked)
    recall = np.concatenate([[0.0], tp / pads, [tp[-1] / pads if len(tp) else 0.0]])
    precision = np.concatenate([[1.0], tp / np.maximum(tp + fp, 1), [0.0]])
    for i in range(len(precision) - 2, -1, -1):
        precision[i] = max(precision[i], precision[i + 1])
    return float(np.sum((recall[1:] - recall[:-1]) * precision[1:]))


def _at(scores: list[float], hits: list[bool], pads: int, threshold: float) -> tuple[float, float]:
    sel = [i for i, s in enumerate(scores) if s >= threshold]
    tp = sum(hits[i] for i in sel)
    return (tp / len(sel) if sel else 1.0), (tp / pads if pads else float("nan"))


@dataclass
class Tally:
    """Scored detections and pads of one band (or all), by the box and by the centre."""

    scores: list[float] = field(default_factory=list)
    hits: list[bool] = field(default_factory=list)
    center_errors: list[float] = field(default_factory=list)
    center_scores: list[float] = field(default_factory=list)
    center_hits: list[bool] = field(default_factory=list)
    pads: int = 0
    frames: int = 0

    def add(self, other: Tally) -> None:
        self.scores += other.scores
        self.hits += other.hits
        self.center_errors += other.center_errors
        self.center_scores += other.center_scores
        self.center_hits += other.center_hits
        self.pads += other.pads
        self.frames += other.frames

    def ap50(self) -> float:
        return average_precision(self.scores, self.hits, self.pads)

    def center_ap(self) -> float:
        return average_precision(self.center_scores, self.center_hits, self.pads)

    def at(self, threshold: float) -> tuple[float, float, list[float]]:
        """Box precision, recall and the hits' centre errors at a score threshold."""
        precision, recall = _at(self.scores, self.hits, self.pads, threshold)
        errors = [
            e
            for s, h, e in zip(self.scores, self.hits, self.center_errors, strict=True)
            if h and s >= threshold
        ]
        return precision, recall, errors

    def center_at(self, threshold: float) -> tuple[float, float]:
        """Centre precision and recall at a score threshold."""
        return _at(self.center_scores, self.center_hits, self.pads, threshold)


def _inside(point: tuple[float, float], boxes: np.ndarray) -> bool:
    x, y = point
    return bool(
        np.any((boxes[:, 0] <= x) & (x <= boxes[:, 2]) & (boxes[:, 1] <= y) & (y <= boxes[:, 3]))
    )


def score_frame(
    detections: list[Detection],
    frame: LabelledFrame,
    in_region: Callable[[tuple[float, float]], bool] | None = None,
    center_fraction: float = CENTER_FRACTION,
) -> Tally:
    """Greedy matching, best score first, by the box and, separately, by the centre; detections
    on ignored (cut-off) pads count for nothing.

    ``in_region`` (of a centre pixel) scores one part of the image: pads centred outside it
    are ignored like cut-off ones, and a false detection counts only if centred inside it.
    """
    keep = [in_region is None or in_region((float(c[0]), float(c[1]))) for c in frame.centers]
    t = Tally(pads=sum(keep), frames=1)
    ranked = sorted(detections, key=lambda d: -d.score)
    free = np.ones(len(frame.boxes), bool)
    for d in ranked:
        box = np.array([d.box_px], np.float64)
        if len(frame.boxes):
            iou = iou_matrix(box, frame.boxes.astype(np.float64))[0]
            iou[~free] = 0.0
            j = int(np.argmax(iou))
            if iou[j] >= 0.5:
                free[j] = False
                if keep[j]:
                    t.scores.append(d.score)
                    t.hits.append(True)
                    t.center_errors.append(
                        float(np.hypot(*(np.array(d.center_px) - frame.centers[j])))
                    )
                continue
        if len(frame.ignore) and iou_matrix(box, frame.ignore.astype(np.float64))[0].max() >= 0.3:
            continue
        if in_region is not None and not in_region(d.center_px):
            continue
        t.scores.append(d.score)
        t.hits.append(False)
        t.center_errors.append(float("nan"))
    sides = np.maximum(frame.boxes[:, 2] - frame.boxes[:, 0], frame.boxes[:, 3] - frame.boxes[:, 1])
    free = np.ones(len(frame.boxes), bool)
    for d in ranked:
        if len(frame.boxes):
            # The distance in units of each pad's larger side: the nearest free pad by that.
            off = np.hypot(*(np.array(d.center_px) - frame.centers).T) / np.maximum(sides, 1e-9)
            off[~free] = np.inf
            j = int(np.argmin(off))
            if off[j] <= center_fraction:
                free[j] = False
                if keep[j]:
                    t.center_scores.append(d.score)
                    t.center_hits.append(True)
                continue
        if len(frame.ignore) and _inside(d.center_px, frame.ignore):
            continue
        if in_region is not None and not in_region(d.center_px):
            continue
        t.center_scores.append(d.score)
        t.center_hits.append(False)
    return t
