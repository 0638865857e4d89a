"""MobileNetV2-SSDLite H-pad detector on onnxruntime (no PyTorch at runtime), in two stages.

Stage one: the frame is squashed to the network's square input, scored on
every anchor, decoded and reduced by non-maximum suppression to the best
``verify_top`` boxes from a low score. Stage two (:mod:`drone_agent.vision.verifier`,
``models/h_verifier_int8.onnx``, the int8 copy of ``h_verifier.onnx``): a small CNN looks again
at each proposal on a full-resolution crop and gives the probability that it is a pad, and a
corrected box. ``refine`` then looks for the H itself inside each box
(:mod:`~drone_agent.vision.detectors.h_in_box`) and takes the H's area centroid when it is
there, far more precise than a regression on a 300-pixel view. Which verified
boxes are detections is the operating point's
(:mod:`~drone_agent.vision.detectors.operating_point`): the verifier's
probability, or a little less where the H's outline or a confident network
confirms the box.
A frame with no detection has *candidates* (``sight``): the network's best
boxes from ``CANDIDATE_SCORE`` that the verifier did not confirm (it rejects
some designs close up: a bare H with a border at 2–5 m, seen and tracked from
higher up), centred where the network puts the centre: the lander only asks
whether one is near its estimate, and the H fit would cost a frame without a
detection a fifth more time.
Where no verified box reaches the operating threshold (``SCORE_THRESHOLD``), the
classical H test gives a second opinion (``second_opinion``) on the network's
``SECOND_OPINION_TOP`` best proposals: an H it fits upright (its template IoU
score ≥ ``SECOND_OPINION_SCORE``) centred on a proposal is a detection
(``source="ssd+classical"``). Two tests that fail differently must both
agree: on real photographs the verifier, trained on renders, doubts real pads
(``drone_agent/vision/MODEL.md``, "On real photographs"), and the classical test
alone fits H's in lettering and circuit boards, but an H shape where the network
also proposes a pad is rare in clutter.
``verifier_path=None`` scores with the network alone. Model files carry
their ``.json`` metadata (anchors, input, crops); see ``drone_agent/vision/MODEL.md``.
"""

from __future__ import annotations

import heapq
import json
import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import onnxruntime as ort

from drone_agent.vision.anchors import AnchorSpec, decode, iou_matrix, make_anchors
from drone_agent.vision.detectors.base import Detection, Detector, Sighting, check_frame
from drone_agent.vision.detectors.classical import undistorted_centroid
from drone_agent.vision.detectors.h_in_box import classical_h_near, refine_center
from drone_agent.vision.detectors.operating_point import (
    CONFIRMED_ODDS,
    CONFIRMING_PROPOSAL,
    SCORE_THRESHOLD,
    OperatingPoint,
)
from drone_agent.vision.fisheye import FisheyeModel
from drone_agent.vision.verifier import DEFAULT_VERIFIER_PATH, PadVerifier

DEFAULT_MODEL_PATH = Path(__file__).resolve().parent.parent / "models" / "ssd_hpad.onnx"
PRE_NMS_TOP = 200  # anchors that go into non-maximum suppression, best first
# A candidate's least network score: a pad's box scores 0.4-0.9 where the verifier fails it,
# the background's best 0.1-0.25 (landing bench, bare H with a border at 1.5-5.5 m).
CANDIDATE_SCORE = 0.3
MAX_CANDIDATES = 2
SECOND_OPINION_TOP = 3
# The least classical H score that counts, chosen for the renders' false detections: 0.5 finds
# most on the real-photo proxy (realset/px4_pads, centre recall 0.21 -> 0.37 at precision 0.98)
# but passes 5 look-alikes in 1000 rendered frames without a pad (target <= 1); 0.8 keeps the
# renders at 1 (that of the SSD alone) and gains 0.21 -> 0.25 there (held-out seed 0).
SECOND_OPINION_SCORE = 0.8
SECOND_OPINION_PROPOSAL = 0.05  # the least network score of a proposal the H test looks at


class SsdDetector(Detector):
    name = "ssd"

    def __init__(
        self,
        model_path: str | Path = DEFAULT_MODEL_PATH,
        score_threshold: float = SCORE_THRESHOLD,
        nms_iou: float = 0.45,
        threads: int = 1,
        refine: bool = True,
        max_detections: int = 10,
        lens: FisheyeModel | None = None,
        confirmed_odds: float = CONFIRMED_ODDS,
        confirming_proposal: float = CONFIRMING_PROPOSAL,
        verifier_path: str | Path | None = DEFAULT_VERIFIER_PATH,
        verify_top: int = 20,
        second_opinion: bool = True,
    ) -> None:
        path = Path(model_path)
        if not path.exists():
            raise FileNotFoundError(
                f"SSD model not found: {path} (train it: python -m drone_agent.vision.lab.train)"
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
        # Without the verifier the network's score is all there is: it cannot confirm itself.
        self.point = OperatingPoint(
            score_threshold,
            confirmed_odds if verifier_path is not None else 1.0,
            confirming_proposal,
        )
        self.verifier = PadVerifier(verifier_path, threads) if verifier_path is not None else None
        # The network's own cut: the verifier re-scores from far lower (as it was trained).
        self.proposal_threshold = (
            self.verifier.proposal_threshold if self.verifier is not None else score_threshold
        )
        self.nms_iou = nms_iou
        self.refine = refine
        self.lens = lens  # when given, refined centres are taken on the undistorted plane
        self.max_detections = max_detections
        # Proposals the verifier re-scores. It trained on the 10 best of each frame, but the
        # far pads the SSD ranks 11th-20th are pads to it too (held-out AP 0.909 -> 0.924 for
        # ~0.6 ms a crop; 30 or 50 find no more).
        self.verify_top = verify_top
        self.second_opinion = second_opinion

    def raw(self, image_bgr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Network outputs for a frame: logits (N,) and regressions (N, 6)."""
        size = self.spec.input_size
        x = cv2.resize(image_bgr, (size, size), interpolation=cv2.INTER_AREA)
        blob = (x.transpose(2, 0, 1)[None].astype(np.float32)) * np.float32(1.0 / 255.0)
        scores, deltas = self.session.run(None, {"image": blob})
        return scores[0], deltas[0]

    def proposals(
        self, image_bgr: np.ndarray, threshold: float, top: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The network's ``top`` best boxes (K, 4), centres (K, 2), pixels, and scores (K,) after NMS."""
        h, w = image_bgr.shape[:2]
        logits, deltas = self.raw(image_bgr)
        t = threshold
        logit_cut = math.log(t / (1.0 - t)) if 0 < t < 1 else -math.inf
        # Skip the sigmoid on the thousands of background anchors.
        keep = np.flatnonzero(logits > logit_cut)
        if len(keep) > PRE_NMS_TOP:  # from a low score thousands pass: NMS only the best
            keep = keep[np.argpartition(-logits[keep], PRE_NMS_TOP)[:PRE_NMS_TOP]]
        if len(keep) == 0:
            return np.zeros((0, 4)), np.zeros((0, 2)), np.zeros(0)
        scores = 1.0 / (1.0 + np.exp(-logits[keep].astype(np.float64)))
        boxes, centers = decode(self.anchors[keep], deltas[keep])
        scale = np.array([w, h, w, h], np.float64)
        boxes_px = boxes * scale
        centers_px = centers * scale[:2]  # labels were pixel / size, as the boxes
        rects = np.concatenate([boxes_px[:, :2], boxes_px[:, 2:] - boxes_px[:, :2]], 1).tolist()
        order = np.asarray(
            cv2.dnn.NMSBoxes(rects, scores.tolist(), threshold, self.nms_iou), np.int64
        ).reshape(-1)[:top]
        return boxes_px[order], centers_px[order], scores[order]

    def verified(self, image_bgr: np.ndarray) -> list[Detection]:
        """The proposals whose verifier probability can make a detection at the operating point
        (a confirmed box's least), with the H's outline where their crop shows it and the
        network's score; the probability as it is (``operate`` applies the point).
        """
        frame = _Frame(image_bgr)
        return [self._refined(frame, d) for d in self._verify(frame, *self._propose(frame))]

    def _propose(self, frame: _Frame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        top = self.verify_top if self.verifier is not None else self.max_detections
        return self.proposals(frame.image, self.proposal_threshold, top)

    def _verify(
        self,
        frame: _Frame,
        boxes_px: np.ndarray,
        centers_px: np.ndarray,
        scores: np.ndarray,
    ) -> list[Detection]:
        h, w = frame.image.shape[:2]
        proposal = scores
        if self.verifier is not None and len(scores):
            scores, verified = self.verifier.score(frame.image, boxes_px)
            # A loose proposal's centre moves with its corrected box; the SSD's own offset of the
            # pad's centre from its box's (the fisheye's) stays.
            centers_px = (
                centers_px
                + (verified[:, :2] + verified[:, 2:] - boxes_px[:, :2] - boxes_px[:, 2:]) / 2
            )
            boxes_px = verified
        keep = np.flatnonzero(scores >= self.point.least_probability)
        return [
            _clipped(boxes_px[k], centers_px[k], float(scores[k]), w, h, float(proposal[k]))
            for k in keep
        ]

    def _refined(self, frame: _Frame, d: Detection) -> Detection:
        """The box with its centre refined to the H's, and the H's outline, where it shows."""
        if not self.refine:
            return d
        refined = refine_center(frame.gray, d.box_px, d.center_px, self.lens)
        if refined is None:
            return d
        return replace(d, center_px=refined[0], outline_px=refined[1])

    def detect(self, image_bgr: np.ndarray) -> list[Detection]:
        frame = _Frame(image_bgr)
        return self._detect(frame, *self._propose(frame))

    def _detect(
        self,
        frame: _Frame,
        boxes_px: np.ndarray,
        centers_px: np.ndarray,
        scores: np.ndarray,
    ) -> list[Detection]:
        verified = self._verify(frame, boxes_px, centers_px, scores)
        detections = self.operate(verified, self.point, lambda d: self._refined(frame, d))
        if self.second_opinion and not any(d.score >= SCORE_THRESHOLD for d in detections):
            agreed = self._second_opinion(frame, boxes_px, scores)
            agreed = [d for d in agreed if d.score >= self.score_threshold]
            if agreed:
                kept = [d for d in detections if all(_apart(d, a) for a in agreed)]
                detections = sorted(agreed + kept, key=lambda d: -d.score)
        return detections[: self.max_detections]

    def _second_opinion(
        self, frame: _Frame, boxes_px: np.ndarray, scores: np.ndarray
    ) -> list[Detection]:
        """Classical H's on the best proposals' crops, on the SSD's score scale: a classical
        score of ``SECOND_OPINION_SCORE`` counts as the operating point, 1.0 as 1.0."""
        gray = frame.gray
        h, w = gray.shape
        out: list[Detection] = []
        for box, p in zip(boxes_px[:SECOND_OPINION_TOP], scores, strict=False):
            if p < SECOND_OPINION_PROPOSAL:
                break  # best first
            found = classical_h_near(gray, box)
            if found is None or found[0] < SECOND_OPINION_SCORE:
                continue
            c, center, outline = found
            score = SCORE_THRESHOLD + (1.0 - SCORE_THRESHOLD) * (c - SECOND_OPINION_SCORE) / (
                1.0 - SECOND_OPINION_SCORE
            )
            if self.lens is not None:
                center = undistorted_centroid(outline, self.lens) or center
            x0, y0, x1, y1 = (float(v) for v in box)
            d = Detection(
                box_px=(max(0.0, x0), max(0.0, y0), min(w - 1.0, x1), min(h - 1.0, y1)),
                center_px=center,
                score=float(score),
                outline_px=outline,
                source="ssd+classical",
            )
            if all(_apart(d, k) for k in out):
                out.append(d)
        return out

    def sight(self, image_bgr: np.ndarray) -> Sighting:
        """The detections; with none, the network's best boxes as candidates (its own scores)."""
        frame = _Frame(image_bgr)
        boxes_px, centers_px, scores = self._propose(frame)
        detections = self._detect(frame, boxes_px, centers_px, scores)
        if detections:
            return Sighting(detections)
        h, w = image_bgr.shape[:2]
        best = np.flatnonzero(scores >= CANDIDATE_SCORE)[:MAX_CANDIDATES]  # NMS order: best first
        candidates = [_clipped(boxes_px[k], centers_px[k], float(scores[k]), w, h) for k in best]
        return Sighting(detections, candidates)

    def operate(
        self,
        verified: list[Detection],
        point: OperatingPoint,
        refine: Callable[[Detection], Detection] | None = None,
    ) -> list[Detection]:
        """The detections at an operating point: each box scored by ``point``, those from its
        threshold best first, each kept unless it overlaps a kept one (NMS on the verified
        boxes), to ``max_detections``.

        ``refine`` (a box -> the box with the H's outline, which can confirm it) runs only on
        the boxes that can still be kept, best first by the most each could score: a box
        under a kept one is dropped whatever its outline. That gives what refining every box
        first would, for one H fit per pad instead of one per overlapping box.
        """
        entries = [(-point.score(d), i, True) for i, d in enumerate(verified)]
        if refine is not None:
            entries = [(-point.boosted(d.score), i, False) for i, d in enumerate(verified)]
        heapq.heapify(entries)
        boxes = list(verified)
        kept: list[Detection] = []
        while entries and len(kept) < self.max_detections:
            negative, i, scored = heapq.heappop(entries)
            if -negative < point.threshold:
                break  # nothing left can reach it
            if (
                kept
                and iou_matrix(
                    np.array([boxes[i].box_px]), np.array([k.box_px for k in kept])
                ).max()
                >= self.nms_iou
            ):
                continue
            if not scored:
                assert refine is not None
                boxes[i] = refine(boxes[i])
                heapq.heappush(entries, (-point.score(boxes[i]), i, True))
                continue
            kept.append(replace(boxes[i], score=-negative))
        return kept


class _Frame:
    """A frame as the stages share it, with its grey image once one asks."""

    def __init__(self, image_bgr: np.ndarray) -> None:
        check_frame(image_bgr)
        self.image = image_bgr
        self._gray: np.ndarray | None = None

    @property
    def gray(self) -> np.ndarray:
        if self._gray is None:
            self._gray = cv2.cvtColor(self.image, cv2.COLOR_BGR2GRAY)
        return self._gray


def _apart(a: Detection, b: Detection) -> bool:
    """Two detections of different pads: centres further apart than a fifth of the larger box."""
    side = max(a.box_px[2] - a.box_px[0], a.box_px[3] - a.box_px[1], b.box_px[2] - b.box_px[0])
    return math.dist(a.center_px, b.center_px) > 0.2 * side


def _clipped(
    box_px: np.ndarray,
    center_px: np.ndarray,
    score: float,
    w: int,
    h: int,
    proposal_score: float | None = None,
) -> Detection:
    """An SSD box as a detection, clipped to the frame."""
    x0, y0, x1, y1 = (float(v) for v in box_px)
    box = (max(0.0, x0), max(0.0, y0), min(w - 1.0, x1), min(h - 1.0, y1))
    center = (float(center_px[0]), float(center_px[1]))
    return Detection(box, center, score, source="ssd", proposal_score=proposal_score)
