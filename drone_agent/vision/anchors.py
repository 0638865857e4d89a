"""SSD anchor boxes and the box/centre encoding shared by training and inference.

Pure numpy (the runtime never imports torch). Boxes are normalised to the
network input, ``[0, 1]`` on both axes, as (cx, cy, w, h) for anchors and
(x0, y0, x1, y1) for boxes. Each anchor regresses six numbers: the box
(SSD's usual encoding with variances 0.1 / 0.2) and the marker's centre
point, which under a fisheye is not the centre of its bounding box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

CENTER_VARIANCE = 0.1
SIZE_VARIANCE = 0.2


@dataclass(frozen=True)
class AnchorSpec:
    input_size: int = 300
    feature_sizes: tuple[int, ...] = (38, 19, 10, 5, 3, 2)
    scales: tuple[float, ...] = (0.05, 0.10, 0.20, 0.38, 0.60, 0.85, 1.0)  # one more than maps
    aspect_ratios: tuple[float, ...] = (0.6, 1.0, 1.6)  # w / h in the (squashed) input

    @property
    def per_location(self) -> int:
        return len(self.aspect_ratios) + 1

    @classmethod
    def for_input(cls, input_size: int, scales: tuple[float, ...] | None = None) -> AnchorSpec:
        """The spec of the SSDLite at a square ``input_size``: its six maps' sizes follow it."""
        spec = cls(input_size=input_size, feature_sizes=feature_sizes_for(input_size))
        if scales is None:
            return spec
        if len(scales) != len(spec.scales) or any(
            not 0.0 < a < b <= 1.0 for a, b in zip(scales, scales[1:], strict=False)
        ):
            raise ValueError(
                f"anchor scales must be {len(spec.scales)} increasing fractions of the input "
                f"in (0, 1], one more than the maps; got {list(scales)}"
            )
        return cls(input_size=input_size, feature_sizes=spec.feature_sizes, scales=scales)


def feature_sizes_for(input_size: int) -> tuple[int, ...]:
    """The sizes of SSDLite's stride-8, 16 and 32 maps and its three extra layers.

    Every downsampling is a stride-2 3 × 3 convolution with padding 1, which rounds up.
    """
    sizes, n = [], input_size
    for halving in range(8):
        n = -(-n // 2)
        if halving >= 2:
            sizes.append(n)
    return tuple(sizes)


def make_anchors(spec: AnchorSpec | None = None) -> np.ndarray:
    """Anchors (N, 4) as (cx, cy, w, h), feature map by feature map, row-major, then per location."""
    spec = spec or AnchorSpec()
    out: list[tuple[float, float, float, float]] = []
    for k, fm in enumerate(spec.feature_sizes):
        s, s_next = spec.scales[k], spec.scales[k + 1]
        shapes = [(s * math.sqrt(a), s / math.sqrt(a)) for a in spec.aspect_ratios]
        shapes.append((math.sqrt(s * s_next), math.sqrt(s * s_next)))
        for i in range(fm):
            for j in range(fm):
                cx, cy = (j + 0.5) / fm, (i + 0.5) / fm
                out.extend((cx, cy, w, h) for w, h in shapes)
    return np.clip(np.array(out, np.float32), 0.0, 1.0)


def iou_matrix(boxes_a: np.ndarray, boxes_b: np.ndarray) -> np.ndarray:
    """IoU between (A, 4) and (B, 4) corner boxes."""
    x0 = np.maximum(boxes_a[:, None, 0], boxes_b[None, :, 0])
    y0 = np.maximum(boxes_a[:, None, 1], boxes_b[None, :, 1])
    x1 = np.minimum(boxes_a[:, None, 2], boxes_b[None, :, 2])
    y1 = np.minimum(boxes_a[:, None, 3], boxes_b[None, :, 3])
    inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
    area_a = (boxes_a[:, 2] - boxes_a[:, 0]) * (boxes_a[:, 3] - boxes_a[:, 1])
    area_b = (boxes_b[:, 2] - boxes_b[:, 0]) * (boxes_b[:, 3] - boxes_b[:, 1])
    return inter / np.maximum(area_a[:, None] + area_b[None, :] - inter, 1e-12)


def anchors_as_corners(anchors: np.ndarray) -> np.ndarray:
    cx, cy, w, h = anchors.T
    return np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], axis=1)


def encode(anchors: np.ndarray, boxes: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """Regression targets (N, 6) of matched boxes (N, 4 corners) and centres (N, 2)."""
    acx, acy, aw, ah = anchors.T
    bw = np.maximum(boxes[:, 2] - boxes[:, 0], 1e-6)
    bh = np.maximum(boxes[:, 3] - boxes[:, 1], 1e-6)
    bcx = (boxes[:, 0] + boxes[:, 2]) / 2
    bcy = (boxes[:, 1] + boxes[:, 3]) / 2
    return np.stack(
        [
            (bcx - acx) / (CENTER_VARIANCE * aw),
            (bcy - acy) / (CENTER_VARIANCE * ah),
            np.log(bw / aw) / SIZE_VARIANCE,
            np.log(bh / ah) / SIZE_VARIANCE,
            (centers[:, 0] - acx) / (CENTER_VARIANCE * aw),
            (centers[:, 1] - acy) / (CENTER_VARIANCE * ah),
        ],
        axis=1,
    ).astype(np.float32)


def decode(anchors: np.ndarray, deltas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Corner boxes (N, 4) and centres (N, 2), normalised, from regressions (N, 6)."""
    acx, acy, aw, ah = anchors.T
    cx = acx + deltas[:, 0] * CENTER_VARIANCE * aw
    cy = acy + deltas[:, 1] * CENTER_VARIANCE * ah
    w = aw * np.exp(np.clip(deltas[:, 2] * SIZE_VARIANCE, -10, 4))
    h = ah * np.exp(np.clip(deltas[:, 3] * SIZE_VARIANCE, -10, 4))
    boxes = np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], axis=1)
    centers = np.stack(
        [acx + deltas[:, 4] * CENTER_VARIANCE * aw, acy + deltas[:, 5] * CENTER_VARIANCE * ah],
        axis=1,
    )
    return boxes, centers


def match(
    anchors: np.ndarray,
    boxes: np.ndarray,
    centers: np.ndarray,
    pos_iou: float = 0.5,
    neg_iou: float = 0.4,
    min_positives: int = 3,
    min_positive_iou: float = 0.1,
) -> tuple[np.ndarray, np.ndarray]:
    """SSD matching: labels (N,) 1 positive / 0 negative / -1 ignored, and targets (N, 6).

    Besides every anchor at ``pos_iou``, each marker takes its ``min_positives`` best
    anchors that reach ``min_positive_iou`` (and always its best one): a far pad, smaller
    than the smallest anchor, would otherwise teach through one anchor only, as in ATSS.
    """
    n = len(anchors)
    labels = np.zeros(n, np.int64)
    targets = np.zeros((n, 6), np.float32)
    if len(boxes) == 0:
        return labels, targets
    iou = iou_matrix(anchors_as_corners(anchors), boxes)
    best_gt = iou.argmax(axis=1)
    best_iou = iou.max(axis=1)
    labels[(best_iou >= neg_iou) & (best_iou < pos_iou)] = -1
    labels[best_iou >= pos_iou] = 1
    k = min(min_positives, n)
    best = np.argpartition(-iou, k - 1, axis=0)[:k]  # (k, markers), unordered
    for j in range(len(boxes)):
        forced = best[:, j][iou[best[:, j], j] >= min_positive_iou]
        forced = np.append(forced, iou[:, j].argmax())  # at least its best anchor
        labels[forced] = 1
        best_gt[forced] = j
    pos = labels == 1
    targets[pos] = encode(anchors[pos], boxes[best_gt[pos]], centers[best_gt[pos]])
    return labels, targets
