"""MobileNetV2-SSDLite H-pad detector on onnxruntime (no PyTorch at runtime).

The frame is squashed to the network's square input, scored on every anchor,
decoded, and reduced by non-maximum suppression. The network also regresses
the pad's centre point; ``refine`` then looks for the H itself inside each box
(:func:`~drone_agent.vision.detectors.classical.find_h` on the crop at a
scale where the H is ~100 px) and takes the H's area centroid when it is
there, which is far more precise than a regression on a 300-pixel view.
That H is also evidence: a box whose crop holds an H of the box's size is
*verified*, and its score is raised (``1 - (1 - s)(1 - verified_weight)``), so
that network proposals down to ``proposal_threshold`` that the H's shape
confirms pass the operating threshold, while unconfirmed ones keep the
network's score. Only the ``verify_top`` best proposals are checked.
The model file is ``models/ssd_hpad.onnx`` with its ``.json`` metadata
(anchors, input); see ``drone_agent/vision/MODEL.md``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import onnxruntime as ort

from drone_agent.vision.anchors import AnchorSpec, decode, make_anchors
from drone_agent.vision.detectors.base import Detection, Detector, check_frame
from drone_agent.vision.detectors.classical import find_h, undistorted_centroid
from drone_agent.vision.fisheye import FisheyeModel

DEFAULT_MODEL_PATH = Path(__file__).resolve().parent.parent / "models" / "ssd_hpad.onnx"


class SsdDetector(Detector):
    name = "ssd"

    def __init__(
        self,
        model_path: str | Path = DEFAULT_MODEL_PATH,
        score_threshold: float = 0.5,
        nms_iou: float = 0.45,
        threads: int = 1,
        refine: bool = True,
        max_detections: int = 10,
        lens: FisheyeModel | None = None,
        proposal_threshold: float = 0.15,
        verified_weight: float = 0.6,
        verify_top: int = 3,
    ) -> None:
        path = Path(model_path)
        if not path.exists():
            raise FileNotFoundError(
                f"SSD model not found: {path} (train it: python -m drone_agent.vision.train)"
            )
        meta = json.loads(path.with_suffix(".json").read_text())
        a = meta["anchors"]
        self.spec = AnchorSpec(
            input_size=int(meta["input_size"]),
            feature_sizes=tuple(a["feature_sizes"]),
            scales=tuple(a["scales"]),
            aspect_ratios=tuple(a["aspect_ratios"]),
        )
        self.anchors = make_anchors(self.spec)
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
        opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        self.session = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
        self.score_threshold = score_threshold
        self.verified_weight = verified_weight if refine else 0.0
        self.verify_top = verify_top
        # The network's own cut: lower when verification can lift a proposal over the threshold.
        self.proposal_threshold = (
            proposal_threshold if self.verified_weight > 0 else score_threshold
        )
        self.nms_iou = nms_iou
        self.refine = refine
        self.lens = lens  # when given, refined centres are taken on the undistorted plane
        self.max_detections = max_detections
        # Logit threshold: skip the sigmoid on the thousands of background anchors.
        t = self.proposal_threshold
        self._logit_threshold = math.log(t / (1.0 - t)) if 0 < t < 1 else -math.inf

    def raw(self, image_bgr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Network outputs for a frame: logits (N,) and regressions (N, 6)."""
        size = self.spec.input_size
        x = cv2.resize(image_bgr, (size, size), interpolation=cv2.INTER_AREA)
        blob = (x.transpose(2, 0, 1)[None].astype(np.float32)) * np.float32(1.0 / 255.0)
        scores, deltas = self.session.run(None, {"image": blob})
        return scores[0], deltas[0]

    def detect(self, image_bgr: np.ndarray) -> list[Detection]:
        check_frame(image_bgr)
        h, w = image_bgr.shape[:2]
        logits, deltas = self.raw(image_bgr)
        keep = np.flatnonzero(logits > self._logit_threshold)
        if len(keep) == 0:
            return []
        scores = 1.0 / (1.0 + np.exp(-logits[keep]))
        boxes, centers = decode(self.anchors[keep], deltas[keep])
        scale = np.array([w, h, w, h], np.float32)
        boxes_px = boxes * scale
        centers_px = centers * scale[:2]  # labels were pixel / size, as the boxes
        rects = [
            [float(b[0]), float(b[1]), float(b[2] - b[0]), float(b[3] - b[1])] for b in boxes_px
        ]
        order = cv2.dnn.NMSBoxes(
            rects, scores.astype(float).tolist(), self.proposal_threshold, self.nms_iou
        )
        gray = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY) if self.refine else None
        out = []
        for rank, i in enumerate(np.asarray(order).reshape(-1)[: self.max_detections]):
            x0, y0, x1, y1 = (float(v) for v in boxes_px[i])
            box = (max(0.0, x0), max(0.0, y0), min(w - 1.0, x1), min(h - 1.0, y1))
            center = (float(centers_px[i][0]), float(centers_px[i][1]))
            score = float(scores[i])
            if gray is not None and rank < max(self.verify_top, 1):
                refined = refine_center(gray, box, center, self.lens)
                if refined is not None:
                    center = refined
                    score = 1.0 - (1.0 - score) * (1.0 - self.verified_weight)
            if score >= self.score_threshold:
                out.append(Detection(box_px=box, center_px=center, score=score))
        out.sort(key=lambda d: -d.score)
        return out


def refine_center(
    gray: np.ndarray,
    box: tuple[float, float, float, float],
    guess: tuple[float, float],
    lens: FisheyeModel | None = None,
) -> tuple[float, float] | None:
    """The H's area centroid inside a pad box (on the undistorted plane with ``lens``), or None."""
    x0, y0, x1, y1 = box
    side = max(x1 - x0, y1 - y0, 8.0)
    m = 0.15 * side
    h, w = gray.shape
    cx0, cy0 = max(0, int(x0 - m)), max(0, int(y0 - m))
    cx1, cy1 = min(w, int(math.ceil(x1 + m))), min(h, int(math.ceil(y1 + m)))
    if cx1 - cx0 < 8 or cy1 - cy0 < 8:
        return None
    crop = gray[cy0:cy1, cx0:cx1]
    # Upsample small pads so the H's strokes survive thresholding; large ones are handled by find_h's pyramid.
    up = 2.0 if side < 60 else 1.0
    if up != 1.0:
        crop = cv2.resize(crop, None, fx=up, fy=up, interpolation=cv2.INTER_LINEAR)
    best: tuple[float, tuple[float, float]] | None = None
    for blob in find_h(crop, min_side_px=0.25 * side * up):
        c = ((blob.center_px[0] + 0.5) / up - 0.5 + cx0, (blob.center_px[1] + 0.5) / up - 0.5 + cy0)
        if lens is not None:
            outline = (blob.outline_px + 0.5) / up - 0.5 + (cx0, cy0)
            c = undistorted_centroid(outline, lens) or c
        expected_h = 0.6 * side
        if not 0.5 * expected_h <= blob.height_px / up <= 1.6 * expected_h:
            continue
        d = math.dist(c, guess)
        if d > 0.35 * side:
            continue
        rank = d - 5.0 * blob.score
        if best is None or rank < best[0]:
            best = (rank, c)
    return best[1] if best is not None else None
