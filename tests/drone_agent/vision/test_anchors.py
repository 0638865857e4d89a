"""Anchors, the box/centre encoding and SSD matching (shared by training and inference)."""

from __future__ import annotations

import json

import numpy as np
import onnxruntime as ort

from drone_agent.vision.anchors import (
    AnchorSpec,
    anchors_as_corners,
    decode,
    encode,
    make_anchors,
    match,
)
from drone_agent.vision.detectors.ssd import DEFAULT_MODEL_PATH


def test_anchor_layout() -> None:
    spec = AnchorSpec()
    anchors = make_anchors(spec)
    assert len(anchors) == sum(f * f for f in spec.feature_sizes) * spec.per_location
    assert anchors.min() >= 0.0 and anchors.max() <= 1.0
    first = anchors[: spec.per_location]
    assert np.allclose(
        first[:, :2], 0.5 / spec.feature_sizes[0]
    )  # the top-left cell of the finest map


def test_encode_decode_round_trip() -> None:
    rng = np.random.default_rng(0)
    anchors = make_anchors()[rng.integers(0, 7000, 50)]
    x0y0 = rng.uniform(0.0, 0.6, (50, 2))
    boxes = np.hstack([x0y0, x0y0 + rng.uniform(0.03, 0.4, (50, 2))]).astype(np.float32)
    centers = ((boxes[:, :2] + boxes[:, 2:]) / 2 + rng.normal(0, 0.005, (50, 2))).astype(np.float32)
    b, c = decode(anchors, encode(anchors, boxes, centers))
    assert np.allclose(b, boxes, atol=1e-5) and np.allclose(c, centers, atol=1e-5)


def test_matching_gives_every_pad_an_anchor_and_ignores_the_ambiguous() -> None:
    anchors = make_anchors()
    boxes = np.array([[0.40, 0.40, 0.46, 0.47], [0.1, 0.1, 0.8, 0.9]], np.float32)
    centers = np.array([[0.43, 0.435], [0.45, 0.5]], np.float32)
    labels, targets = match(anchors, boxes, centers)
    corners = anchors_as_corners(anchors)
    for box in boxes:
        hit = labels == 1
        assert np.any(hit & (np.abs(corners - box).max(axis=1) < 0.1))
    assert np.any(labels == -1) and (labels == 0).sum() > 7000
    b, _ = decode(anchors[labels == 1], targets[labels == 1])
    assert all(min(np.abs(bb - box).max() for box in boxes) < 1e-4 for bb in b)
    empty_labels, _ = match(anchors, np.zeros((0, 4), np.float32), np.zeros((0, 2), np.float32))
    assert not empty_labels.any()


def test_a_pad_smaller_than_every_anchor_still_teaches_through_several() -> None:
    """A far pad (2 % of the frame, under the smallest anchor) gets its three best anchors."""
    anchors = make_anchors()
    box = np.array([[0.512, 0.301, 0.533, 0.324]], np.float32)
    labels, targets = match(anchors, box, (box[:, :2] + box[:, 2:]) / 2)
    assert (labels == 1).sum() >= 3
    b, _ = decode(anchors[labels == 1], targets[labels == 1])
    assert np.allclose(b, box, atol=1e-5)
    far = np.array([[0.9, 0.9, 0.99, 0.99]], np.float32)  # its best anchors, not any anchor
    labels, _ = match(anchors, np.vstack([box, far]), np.zeros((2, 2), np.float32))
    pos = anchors[labels == 1]
    assert np.all((np.abs(pos[:, 0] - 0.52) < 0.05) | (pos[:, 0] > 0.85))


def test_the_maps_follow_the_input_size_of_the_committed_network() -> None:
    assert AnchorSpec.for_input(300) == AnchorSpec()  # the layout the 300 × 300 SSD was made with
    size = json.loads(DEFAULT_MODEL_PATH.with_suffix(".json").read_text())["input_size"]
    net = ort.InferenceSession(str(DEFAULT_MODEL_PATH), providers=["CPUExecutionProvider"])
    scores, _ = net.run(None, {"image": np.zeros((1, 3, size, size), np.float32)})
    assert scores.shape[1] == len(make_anchors(AnchorSpec.for_input(size)))
