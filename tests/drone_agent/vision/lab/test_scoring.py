"""Centre scoring, as the landing uses a detection, on hand-made frames."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.lab import evaluate as ev
from drone_agent.vision.lab.scoring import LabelledFrame, Tally, score_frame


def _frame(boxes: list[tuple[float, float, float, float]], ignore=()) -> LabelledFrame:  # type: ignore[no-untyped-def]
    b = np.array(boxes, float).reshape(-1, 4)
    return LabelledFrame(
        np.zeros((10, 10, 3), np.uint8),
        b,
        (b[:, :2] + b[:, 2:]) / 2,
        np.array(ignore, float).reshape(-1, 4),
        "b",
    )


def _at(cx: float, cy: float, side: float, score: float) -> Detection:
    h = side / 2
    return Detection(box_px=(cx - h, cy - h, cx + h, cy + h), center_px=(cx, cy), score=score)


def test_a_centred_box_inside_a_sheet_label_is_a_centre_hit_not_a_box_hit() -> None:
    # The label boxes the whole sheet (200 px); the detector boxes the pad within it (80 px).
    t = score_frame([_at(100, 100, 80, 0.9)], _frame([(0, 0, 200, 200)]))
    assert t.hits == [False]  # IoU 0.16
    assert t.center_hits == [True]
    assert t.center_at(0.5) == (1.0, 1.0)
    assert t.center_ap() == pytest.approx(1.0)


def test_the_hit_radius_is_the_fraction_of_the_larger_side() -> None:
    wide = _frame([(0, 0, 200, 100)])  # centre (100, 50), larger side 200: radius 40 px at 0.2
    assert score_frame([_at(135, 50, 60, 0.9)], wide).center_hits == [True]
    assert score_frame([_at(145, 50, 60, 0.9)], wide).center_hits == [False]
    assert score_frame([_at(145, 50, 60, 0.9)], wide, center_fraction=0.25).center_hits == [True]


def test_one_hit_per_pad_best_score_first_and_ignored_pads_count_for_nothing() -> None:
    two = _frame([(0, 0, 100, 100), (300, 300, 400, 400)])
    t = score_frame([_at(52, 50, 40, 0.6), _at(50, 50, 40, 0.9), _at(800, 50, 40, 0.95)], two)
    # Best first: the false one, the 0.9 hit, then the duplicate of the same pad (false).
    assert t.center_scores == [0.95, 0.9, 0.6]
    assert t.center_hits == [False, True, False]
    p, r = t.center_at(0.7)
    assert (p, r) == (0.5, 0.5)
    assert t.center_ap() == pytest.approx(0.25)  # recall 0.5 reached at precision 0.5
    cut = score_frame([_at(505, 20, 30, 0.9)], _frame([], ignore=[(490, 0, 520, 40)]))
    assert cut.center_scores == [] and cut.pads == 0


def test_evaluate_reports_centre_figures_for_an_odd_sized_pinhole_photo(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    images, labels = tmp_path / "images", tmp_path / "labels"
    images.mkdir()
    labels.mkdir()
    # A pinhole photo of odd size, no calibration: a dark sheet with a white H, labelled by the
    # whole sheet (the H's pad box is well inside it).
    img = np.full((333, 517, 3), 70, np.uint8)
    cv2.rectangle(img, (150, 80), (330, 260), (30, 30, 30), -1)
    for x0, y0, x1, y1 in ((205, 133, 218, 207), (262, 133, 275, 207), (205, 164, 275, 176)):
        cv2.rectangle(img, (x0, y0), (x1, y1), (235, 235, 235), -1)
    cv2.imwrite(str(images / "sheet.png"), img)
    (labels / "sheet.txt").write_text(f"0 {240 / 517} {170 / 333} {180 / 517} {180 / 333}\n")
    # A photo the labels call empty that holds the same H: its detection is a false one.
    cv2.imwrite(str(images / "floor.png"), img)
    (labels / "floor.txt").write_text("")
    assert (
        ev.main(["--detector", "classical", "--images", str(images), "--labels", str(labels)]) == 0
    )
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["center_recall"] == 1.0
    assert result["center_precision"] == 0.5
    assert result["center_fraction"] == 0.2
    assert result["negative_frames"] == 1


def test_tally_adds_centre_lists() -> None:
    a, b = Tally(), score_frame([_at(50, 50, 40, 0.9)], _frame([(0, 0, 100, 100)]))
    a.add(b)
    a.add(b)
    assert a.center_hits == [True, True] and a.pads == 2
