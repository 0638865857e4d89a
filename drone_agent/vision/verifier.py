"""The SSD's second stage: a small CNN that re-scores each proposal on a full-resolution crop.

The SSD sees the whole 900 × 720 frame squashed to 300 × 300, where a pad at
15 m is 5–10 pixels wide: it finds the pads but scores many of them no
higher than the rings, letters and roof fittings around them. The verifier
looks again at each of the SSD's best proposals, on a crop of the frame at
full resolution (the box and a margin of context, ``CROP_CONTEXT``), and
gives a probability that it is an H pad plus a corrected box. Its scores
rank pads above look-alikes far better than the SSD's own, which is what
AP and the false detections per 1000 frames measure.

Runtime: numpy, OpenCV and onnxruntime (no PyTorch). :func:`crops` is also
what ``train_verifier`` trains on, so both stages always cut the same crops,
and :func:`label_boxes` is what it calls a pad.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import onnxruntime as ort

from drone_agent.vision.anchors import iou_matrix

FLOAT_VERIFIER_PATH = Path(__file__).with_name("models") / "h_verifier.onnx"  # train_verifier's


def int8_path(float_path: Path) -> Path:
    """Where :mod:`~drone_agent.vision.lab.quantize` puts the int8 copy of a float verifier."""
    return float_path.with_name(float_path.stem + "_int8.onnx")


# What the detector runs: the int8 copy, 0.36 ms a crop against 0.55 ms on one core (quantize.py).
DEFAULT_VERIFIER_PATH = int8_path(FLOAT_VERIFIER_PATH)
CROP_SIZE = 48  # pixels of the square crop the network sees
CROP_CONTEXT = 1.6  # crop side / the box's longer side
BOX_SCALE = 0.25  # regression targets: corner offsets / crop side, divided by this
# How training labels a box by its IoU with a pad (label_boxes): >= POS_IOU a pad, < NEG_IOU not,
# between: the box is learnt, not the label.
POS_IOU, NEG_IOU = 0.5, 0.35


def crop_windows(boxes: np.ndarray) -> np.ndarray:
    """(N, 3): left, top and side (whole pixels) of the square crop around each box (N, 4)."""
    b = np.asarray(boxes, np.float64).reshape(-1, 4)
    side = np.maximum(np.round(np.maximum(b[:, 2] - b[:, 0], b[:, 3] - b[:, 1]) * CROP_CONTEXT), 12)
    left = np.round((b[:, 0] + b[:, 2] - side) / 2)
    top = np.round((b[:, 1] + b[:, 3] - side) / 2)
    return np.stack([left, top, side], axis=1)


def label_boxes(
    boxes: np.ndarray, pads: np.ndarray, ignore: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What training makes of each box (N, 4): label (1 a pad, 0 not, -1 neither), box target, regress.

    ``pads`` (P, 4), pixels; ``ignore`` (J, 4): pads cut by the border, neither a pad nor not one.
    The target is the best pad's box in the crop's coordinates (:func:`encode_boxes`).
    """
    label = np.zeros(len(boxes), np.int8)
    target = np.zeros((len(boxes), 4), np.float32)
    regress = np.zeros(len(boxes), bool)
    if len(pads):
        iou = iou_matrix(boxes, pads.astype(np.float64))
        best = iou.max(axis=1)
        label[best >= NEG_IOU] = -1
        label[best >= POS_IOU] = 1
        regress = best >= NEG_IOU
        target = encode_boxes(crop_windows(boxes), pads[iou.argmax(axis=1)]).astype(np.float32)
    if len(ignore):
        near = iou_matrix(boxes, ignore.astype(np.float64)).max(axis=1) >= 0.3
        label[near & (label == 0)] = -1
    return label, target, regress


def crops(image_bgr: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(N, CROP_SIZE, CROP_SIZE, 3) uint8 crops, the frame's border replicated past its edges."""
    h, w = image_bgr.shape[:2]
    out = np.empty((len(np.reshape(boxes, (-1, 4))), CROP_SIZE, CROP_SIZE, 3), np.uint8)
    for k, (left, top, side) in enumerate(crop_windows(boxes)):
        x0, y0, n = int(left), int(top), int(side)
        # Bounds clamped at 0 too: a negative end would slice from the far side of the frame.
        window = image_bgr[max(0, y0) : max(0, min(h, y0 + n)), max(0, x0) : max(0, min(w, x0 + n))]
        if window.shape[0] < n or window.shape[1] < n:
            if window.size == 0:  # wholly outside the frame: nothing to see
                out[k] = 0
                continue
            pad_top, pad_left = max(0, -y0), max(0, -x0)
            window = cv2.copyMakeBorder(
                window,
                pad_top,
                n - window.shape[0] - pad_top,
                pad_left,
                n - window.shape[1] - pad_left,
                cv2.BORDER_REPLICATE,
            )
        area = n > CROP_SIZE  # shrinking: average, so thin strokes survive as in the SSD's input
        out[k] = cv2.resize(
            window,
            (CROP_SIZE, CROP_SIZE),
            interpolation=cv2.INTER_AREA if area else cv2.INTER_LINEAR,
        )
    return out


def encode_boxes(windows: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Regression targets (N, 4): each true box's corners in its crop's frame."""
    left, top, side = windows.T
    x0y0 = np.stack([left, top, left, top], axis=1)
    return ((boxes - x0y0) / side[:, None] - REST_BOX) / BOX_SCALE


def decode_boxes(windows: np.ndarray, deltas: np.ndarray) -> np.ndarray:
    left, top, side = windows.T
    x0y0 = np.stack([left, top, left, top], axis=1)
    return x0y0 + (deltas * BOX_SCALE + REST_BOX) * side[:, None]


# The regression's zero: the square box the crop was cut around (a square proposal's own).
REST_BOX = np.array(
    [
        0.5 - 0.5 / CROP_CONTEXT,
        0.5 - 0.5 / CROP_CONTEXT,
        0.5 + 0.5 / CROP_CONTEXT,
        0.5 + 0.5 / CROP_CONTEXT,
    ]
)


def as_blob(batch: np.ndarray) -> np.ndarray:
    """uint8 (N, S, S, 3) BGR crops to the network's float input (N, 3, S, S)."""
    return np.ascontiguousarray(batch.transpose(0, 3, 1, 2), np.float32) * np.float32(1.0 / 255.0)


class PadVerifier:
    """Scores proposals: probability (N,) that each is an H pad, and its corrected box (N, 4)."""

    def __init__(self, model_path: str | Path = DEFAULT_VERIFIER_PATH, threads: int = 1) -> None:
        path = Path(model_path)
        if not path.exists():
            raise FileNotFoundError(
                f"verifier model not found: {path} "
                "(train it: python -m drone_agent.vision.lab.train_verifier, which quantizes it too; "
                "or quantize a float one: python -m drone_agent.vision.lab.quantize)"
            )
        meta = json.loads(path.with_suffix(".json").read_text())
        if int(meta["crop_size"]) != CROP_SIZE or float(meta["crop_context"]) != CROP_CONTEXT:
            raise ValueError(f"{path} was trained on other crops than this code cuts")
        #: The SSD's boxes are proposals from this score on (as in training).
        self.proposal_threshold = float(meta["proposal_threshold"])
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
        self.path = path
        self.session = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])

    def score(self, image_bgr: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        boxes = np.asarray(boxes, np.float64).reshape(-1, 4)
        if len(boxes) == 0:
            return np.zeros(0), np.zeros((0, 4))
        logits, deltas = self.session.run(None, {"crops": as_blob(crops(image_bgr, boxes))})
        probs = 1.0 / (1.0 + np.exp(-logits.reshape(-1).astype(np.float64)))
        return probs, decode_boxes(crop_windows(boxes), deltas.astype(np.float64))
