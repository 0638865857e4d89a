"""Choosing the SSD's operating point by replaying what the detector verified once per frame."""

from __future__ import annotations

import json

import numpy as np
import pytest

from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.detectors.operating_point import OperatingPoint
from drone_agent.vision.detectors.ssd import SsdDetector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.lab import operating_point as op
from drone_agent.vision.lab.dataset import SceneSampler
from drone_agent.vision.lab.evaluate import LabelledFrame


def test_the_replay_gives_what_detect_gives_at_the_detectors_own_point() -> None:
    lens = CameraCalibration.load().model
    detector = SsdDetector(lens=lens)
    floor = SsdDetector(lens=lens, score_threshold=0.5)
    sampler = SceneSampler(CameraCalibration.load(), seed=4, split="eval")
    seen = 0
    for i in range(12):
        image = sampler.sample(i, with_marker=i % 4 != 3).image
        replayed = floor.operate(floor.verified(image), detector.point)
        assert replayed == detector.detect(image)
        seen += len(replayed)
    assert seen > 0, "no frame had a detection: the comparison proved nothing"


def _frame(band: str, boxes: list[tuple[float, float, float, float]]) -> LabelledFrame:
    b = np.array(boxes, float).reshape(-1, 4)
    return LabelledFrame(
        np.zeros((8, 8, 3), np.uint8), b, (b[:, :2] + b[:, 2:]) / 2, np.zeros((0, 4)), band
    )


def _points(*thresholds: float) -> list[OperatingPoint]:
    return [OperatingPoint(t, 1.0, 1.0) for t in thresholds]


def test_the_chosen_point_has_the_most_worst_seed_recall_within_the_false_detection_bound() -> None:
    detector = SsdDetector(verifier_path=None)  # operate() needs no network
    pad = (10.0, 10.0, 50.0, 50.0)

    outline = np.array([[20.0, 20.0], [40.0, 20.0], [40.0, 40.0], [20.0, 40.0]])

    def kept(pad_score: float, false_score: float) -> list[tuple[LabelledFrame, list]]:
        return [
            (_frame("1-3 m", [pad]), [Detection(pad, (30.0, 30.0), pad_score, outline)]),
            (_frame("no pad", []), [Detection(pad, (30.0, 30.0), false_score, outline)]),
        ]

    points = _points(0.8, 0.9, 0.95)
    p80, _, p95 = points
    # Seed A: the pad at 0.92, a look-alike at 0.85; seed B: the pad at 0.97, a look-alike at 0.93.
    a = op.replay(detector, kept(0.92, 0.85), points)
    b = op.replay(detector, kept(0.97, 0.93), points)
    assert (a[p80].hits, a[p80].false_on_empty) == (1, 1)
    assert (a[p95].hits, b[p95].hits) == (0, 1)
    # 0.8 and 0.9 let a look-alike through on seed B (1 in 1 frame); 0.95 is clean but finds
    # seed A's pad no more: the one point within bounds.
    assert op.choose({0: a, 1: b}, max_false_per_1000=1.0) == p95
    assert op.choose({0: a}, max_false_per_1000=1.0) == points[1]
    assert op.choose({0: a, 1: b}, max_false_per_1000=0.0) == p95
    never = op.replay(detector, kept(0.92, 0.99), points)
    assert op.choose({0: never}, max_false_per_1000=1.0) is None


def test_a_confirmed_pad_passes_below_the_threshold_an_unconfirmed_look_alike_does_not() -> None:
    detector = SsdDetector(verifier_path=None)
    pad, other = (10.0, 10.0, 50.0, 50.0), (100.0, 10.0, 140.0, 50.0)
    # The verifier doubts the pad (0.96) but the network is sure of it (0.6); it is surer of a
    # look-alike (0.97) that the network scored 0.1 and whose crop shows no H.
    kept = [
        (
            _frame("1-3 m", [pad]),
            [
                Detection(pad, (30.0, 30.0), 0.96, proposal_score=0.6),
                Detection(other, (120.0, 30.0), 0.97, proposal_score=0.1),
            ],
        ),
    ]
    plain, confirming = OperatingPoint(0.98, 1.0, 0.35), OperatingPoint(0.98, 3.0, 0.35)
    tallies = op.replay(detector, kept, [plain, confirming])
    assert tallies[plain].hits == 0
    assert tallies[confirming].hits == 1
    found = detector.operate(kept[0][1], confirming)
    assert [d.box_px for d in found] == [pad]
    assert found[0].score == pytest.approx(0.96 * 3 / (0.04 + 0.96 * 3))  # odds 24 -> 72


def test_with_confidence_a_few_false_detections_in_a_few_thousand_frames_are_not_enough() -> None:
    # Two points on three seeds of 3 000 frames without a pad: both have at most 1 per 1 000
    # on each seed, but 4 in 9 000 could be a rate of 1.02 per 1 000 (95 % upper bound).
    def seeds(false: list[int], recall: float) -> list[op.PointTally]:
        return [op.PointTally(round(1000 * recall), 1000, f, 3000) for f in false]

    loose, strict = OperatingPoint(0.93, 1.0, 1.0), OperatingPoint(0.94, 1.0, 1.0)
    per_seed = {
        seed: {loose: a, strict: b}
        for seed, a, b in zip(
            (0, 1, 2), seeds([1, 3, 0], 0.76), seeds([0, 0, 0], 0.74), strict=True
        )
    }
    assert op.choose(per_seed, max_false_per_1000=1.0) == loose  # the counts alone
    assert op.choose(per_seed, max_false_per_1000=1.0, confidence=0.95) == strict
    # 3 in 9 000 is within the bound (0.86 per 1 000), and then the recall decides.
    per_seed[1][loose] = op.PointTally(760, 1000, 2, 3000)
    assert op.choose(per_seed, max_false_per_1000=1.0, confidence=0.95) == loose
    # The exact Poisson bounds: 0 events -> 3.00, 1 -> 4.74, 3 -> 7.75 (one-sided 95 %).
    for count, bound in ((0, 2.996), (1, 4.744), (3, 7.754)):
        assert op.poisson_upper_bound(count, 0.95) == pytest.approx(bound, abs=1e-3)


def test_the_command_prints_the_grid_and_its_choice_as_json(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["--seeds", "5", "--per-band", "1", "--negatives", "4"]
    grid = ["--thresholds", "0.95,0.85", "--confirmed-odds", "1,2", "--confirming-proposals", "0.3"]
    assert op.main([*argv, *grid]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    result = json.loads(out[-1])
    assert result["confidence"] == 0.95
    assert [(r["threshold"], r["confirmed_odds"]) for r in result["grid"]] == [
        (0.85, 1.0),
        (0.85, 2.0),
        (0.95, 1.0),
        (0.95, 2.0),
    ]
    for row in result["grid"]:
        assert row["confirming_proposal"] == 0.3
        assert row["seeds"]["5"]["empty_frames"] == 4
        assert 0.0 <= row["seeds"]["5"]["recall"] <= 1.0
    rows = {(r["threshold"], r["confirmed_odds"]): r["seeds"]["5"] for r in result["grid"]}
    # A higher threshold never finds more or errs more; nor do smaller odds.
    for k in (1.0, 2.0):
        assert rows[(0.95, k)]["recall"] <= rows[(0.85, k)]["recall"]
        assert rows[(0.95, k)]["false_detections"] <= rows[(0.85, k)]["false_detections"]
    for t in (0.85, 0.95):
        assert rows[(t, 1.0)]["recall"] <= rows[(t, 2.0)]["recall"]
        assert rows[(t, 1.0)]["false_detections"] <= rows[(t, 2.0)]["false_detections"]


@pytest.mark.parametrize(
    "bad",
    [
        ["--seeds", "0,a"],
        ["--confirmed-odds", "0.5"],
        ["--confirming-proposals", "1.5"],
        ["--thresholds", "0.5,x"],
        ["--negatives", "0"],
        ["--confidence", "1"],
        ["--verifier", "none"],
    ],
)
def test_bad_options_are_refused(bad: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        op.main(bad)
    assert exc.value.code == 2 and "error:" in capsys.readouterr().err
