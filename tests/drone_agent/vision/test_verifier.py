"""The SSD's second stage: crops, box encoding, the committed verifier model on rendered views."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from drone_agent.sim.camera import CameraRenderer
from drone_agent.sim.world import World
from drone_agent.vision.fisheye import rotation_from_rpy
from drone_agent.vision.verifier import (
    CROP_SIZE,
    DEFAULT_VERIFIER_PATH,
    PadVerifier,
    crop_windows,
    crops,
    decode_boxes,
    encode_boxes,
    label_boxes,
)

from .conftest import marker_down


@pytest.fixture(scope="module")
def verifier() -> PadVerifier:
    return PadVerifier(threads=1)


def _pad_view(
    renderer: CameraRenderer,
    world: World,
    h: float,
    dn: float,
    de: float,
    rpy: tuple[float, float, float] = (0, 0, 0),
) -> tuple[np.ndarray, np.ndarray]:
    m = world.marker("destination")
    pos = np.array([m.north_m + dn, m.east_m + de, marker_down(world) - h])
    R = rotation_from_rpy(*(math.radians(a) for a in rpy))  # noqa: N806
    proj = renderer.project_marker("destination", pos, R)
    assert proj.visible and proj.bbox_px is not None
    return renderer.render(pos, R, 1.0), np.array(proj.bbox_px, np.float64)


def test_a_crop_is_the_box_with_context_and_replicates_the_border() -> None:
    image = np.zeros((720, 900, 3), np.uint8)
    image[:, :450] = 200  # left half bright
    box = np.array([[400.0, 300.0, 500.0, 400.0]])  # straddles the edge between the halves
    ((left, top, side),) = crop_windows(box)
    assert side == 160 and (left, top) == (370, 270)
    c = crops(image, box)
    assert c.shape == (1, CROP_SIZE, CROP_SIZE, 3) and c.dtype == np.uint8
    assert c[0, :, : CROP_SIZE // 4].min() == 200 and c[0, :, -CROP_SIZE // 4 :].max() == 0
    # Past the frame's edge the last row/column repeats; wholly outside there is nothing.
    outside = [[2000, 2000, 2100, 2100], [10, -330, 370, -270], [-300, 10, -250, 300]]
    edge = crops(image, np.array([[-40.0, -40.0, 20.0, 20.0], *outside]))
    assert edge[0].min() == 200 and (edge[1:] == 0).all()


def test_box_encoding_round_trips() -> None:
    rng = np.random.default_rng(3)
    proposals = rng.uniform(0, 400, (20, 2))
    proposals = np.hstack([proposals, proposals + rng.uniform(8, 200, (20, 2))])
    truth = proposals + rng.normal(0, 5, (20, 4))
    windows = crop_windows(proposals)
    assert np.allclose(decode_boxes(windows, encode_boxes(windows, truth)), truth)
    # No correction gives a square proposal back (to the crop's whole-pixel placement).
    square = np.hstack([proposals[:, :2], proposals[:, :2] + 40.0])
    assert np.abs(decode_boxes(crop_windows(square), np.zeros((20, 4))) - square).max() <= 1.0


def test_training_labels_boxes_by_their_overlap_with_the_pads() -> None:
    pad = np.array([[100.0, 100.0, 140.0, 140.0]])
    boxes = np.array(
        [
            [102.0, 98.0, 141.0, 138.0],  # IoU 0.9: a pad
            [90.0, 90.0, 150.0, 150.0],  # IoU 0.44: its box is learnt, not its label
            [90.0, 90.0, 170.0, 170.0],  # IoU 0.25: not a pad
            [300.0, 300.0, 340.0, 340.0],  # ground
            [500.0, 20.0, 540.0, 60.0],  # on a pad cut by the border: neither
        ]
    )
    ignore = np.array([[505.0, 0.0, 545.0, 55.0]])
    label, target, regress = label_boxes(boxes, pad, ignore)
    assert label.tolist() == [1, -1, 0, 0, -1]
    assert regress.tolist() == [True, True, False, False, False]
    windows = crop_windows(boxes[:2])
    assert np.allclose(decode_boxes(windows, target[:2].astype(np.float64)), pad, atol=1e-3)
    no_pad, _, none = label_boxes(boxes, np.zeros((0, 4)), np.zeros((0, 4)))
    assert (no_pad == 0).all() and not none.any()


@pytest.mark.parametrize("view", [(3.0, 0.2, -0.3), (8.0, 3.0, -2.0), (14.0, -5.0, 6.0)])
def test_it_says_pad_on_a_pad_and_corrects_a_loose_box(
    verifier: PadVerifier,
    renderer: CameraRenderer,
    world: World,
    view: tuple[float, float, float],
) -> None:
    image, box = _pad_view(renderer, world, *view)
    w, h = box[2] - box[0], box[3] - box[1]
    loose = box + np.array([-0.2 * w, 0.1 * h, 0.1 * w, 0.25 * h])  # what a 300-px SSD gives
    probs, fixed = verifier.score(image, np.array([box, loose]))
    assert probs[0] > 0.9 and probs[1] > 0.5
    assert np.abs(fixed[1] - box).max() < np.abs(loose - box).max()


def test_it_says_no_pad_on_ground_beside_it(
    verifier: PadVerifier, renderer: CameraRenderer, world: World
) -> None:
    image, box = _pad_view(renderer, world, 6.0, 0.0, 0.0)
    side = box[2] - box[0]
    beside = [box + np.array([dx, dy, dx, dy]) for dx, dy in ((-2.2 * side, 0), (0, 2.0 * side))]
    probs, _ = verifier.score(image, np.array(beside))
    assert (probs < 0.2).all()


def test_no_boxes_no_work(verifier: PadVerifier) -> None:
    probs, boxes = verifier.score(np.zeros((720, 900, 3), np.uint8), np.zeros((0, 4)))
    assert probs.shape == (0,) and boxes.shape == (0, 4)


def test_a_missing_or_mismatched_model_is_refused(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="train_verifier"):
        PadVerifier(tmp_path / "none.onnx")
    onnx = tmp_path / "v.onnx"
    shutil.copy(DEFAULT_VERIFIER_PATH, onnx)
    meta = json.loads(DEFAULT_VERIFIER_PATH.with_suffix(".json").read_text())
    onnx.with_suffix(".json").write_text(json.dumps({**meta, "crop_size": 64}))
    with pytest.raises(ValueError, match="other crops"):
        PadVerifier(onnx)
