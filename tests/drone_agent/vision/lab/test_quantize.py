"""The int8 verifier the detector runs: made from the committed float one, and scoring as it does."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from drone_agent.vision.anchors import iou_matrix
from drone_agent.vision.detectors.ssd import SCORE_THRESHOLD, SsdDetector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.lab.dataset import SceneSampler
from drone_agent.vision.lab.quantize import quantize_verifier
from drone_agent.vision.verifier import (
    DEFAULT_VERIFIER_PATH,
    FLOAT_VERIFIER_PATH,
    PadVerifier,
    int8_path,
)

THRESHOLD = SCORE_THRESHOLD  # the detector's operating point


@pytest.fixture(scope="module")
def held_out() -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Frames the calibration never saw (the eval split), each with its proposals and pad boxes."""
    sampler = SceneSampler(CameraCalibration.load(), seed=5, split="eval", pool_size=8)
    ssd = SsdDetector(threads=1, refine=False, verifier_path=FLOAT_VERIFIER_PATH)
    assert ssd.verifier is not None
    out = []
    for i in range(60):
        s = sampler.sample(i)
        boxes, _, _ = ssd.proposals(s.image, ssd.verifier.proposal_threshold, ssd.verify_top)
        out.append((s.image, boxes, s.boxes.astype(np.float64)))
    return out


def _scores(
    verifier: PadVerifier, frames: list[tuple[np.ndarray, np.ndarray, np.ndarray]]
) -> tuple[np.ndarray, np.ndarray]:
    """Every proposal's probability, and whether it is on a pad (IoU >= 0.5)."""
    probs, pads = [], []
    for image, boxes, truth in frames:
        probs.append(verifier.score(image, boxes)[0])
        on = iou_matrix(boxes, truth).max(axis=1) >= 0.5 if len(truth) else np.zeros(len(boxes))
        pads.append(on.astype(bool))
    return np.concatenate(probs), np.concatenate(pads)


def _agree(
    a: PadVerifier, b: PadVerifier, frames: list[tuple[np.ndarray, np.ndarray, np.ndarray]]
) -> tuple[float, float, int]:
    """Median |logit difference|, share of pads on the same side of the threshold, pads."""
    pa, on = _scores(a, frames)
    pb, _ = _scores(b, frames)
    same = np.mean((pa[on] >= THRESHOLD) == (pb[on] >= THRESHOLD))
    return float(np.median(np.abs(_logit(pa) - _logit(pb)))), float(same), int(on.sum())


def _logit(p: np.ndarray) -> np.ndarray:
    p = np.clip(p, 1e-6, 1 - 1e-6)
    return np.log(p / (1 - p))


def test_the_detector_runs_the_int8_copy_of_the_committed_float_verifier() -> None:
    assert int8_path(FLOAT_VERIFIER_PATH) == DEFAULT_VERIFIER_PATH
    meta = json.loads(DEFAULT_VERIFIER_PATH.with_suffix(".json").read_text())
    digest = hashlib.sha256(FLOAT_VERIFIER_PATH.read_bytes()).hexdigest()
    assert meta["quantized"]["from_sha256"] == digest  # re-quantize after retraining
    assert DEFAULT_VERIFIER_PATH.stat().st_size < FLOAT_VERIFIER_PATH.stat().st_size / 3


def test_the_int8_verifier_scores_held_out_pads_as_the_float_one_does(
    held_out: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
) -> None:
    median, same, pads = _agree(
        PadVerifier(FLOAT_VERIFIER_PATH), PadVerifier(DEFAULT_VERIFIER_PATH), held_out
    )
    assert pads >= 40
    assert median < 0.2 and same >= 0.95


def test_quantizing_calibrates_on_training_frames_and_keeps_the_scores(
    tmp_path: Path, held_out: list[tuple[np.ndarray, np.ndarray, np.ndarray]]
) -> None:
    float_copy = tmp_path / "v.onnx"
    float_copy.write_bytes(FLOAT_VERIFIER_PATH.read_bytes())
    float_copy.with_suffix(".json").write_text(FLOAT_VERIFIER_PATH.with_suffix(".json").read_text())
    meta = quantize_verifier(float_copy, frames=40)
    out = tmp_path / "v_int8.onnx"
    quantized = meta["quantized"]
    assert isinstance(quantized, dict)
    assert out.exists() and quantized["calibration_frames"] == 40
    assert json.loads(out.with_suffix(".json").read_text())["crop_size"] == meta["crop_size"]
    assert not list(tmp_path.glob("*prepared*"))  # the intermediate model is cleaned up
    median, same, _ = _agree(PadVerifier(float_copy), PadVerifier(out), held_out)
    assert median < 0.3 and same >= 0.9
