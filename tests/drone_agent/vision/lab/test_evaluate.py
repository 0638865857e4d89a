"""Detector scoring: matching, AP, and the labelled-folder mode of the evaluate command."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import pytest

from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.lab import evaluate as ev


def _frame(
    boxes: list[tuple[float, float, float, float]],
    ignore: Sequence[tuple[float, float, float, float]] = (),
) -> ev.LabelledFrame:
    b = np.array(boxes, float).reshape(-1, 4)
    return ev.LabelledFrame(
        np.zeros((10, 10, 3), np.uint8),
        b,
        (b[:, :2] + b[:, 2:]) / 2,
        np.array(ignore, float).reshape(-1, 4),
        "b",
    )


def _det(box: tuple[float, float, float, float], score: float, dx: float = 0.0) -> Detection:
    return Detection(
        box_px=box, center_px=((box[0] + box[2]) / 2 + dx, (box[1] + box[3]) / 2), score=score
    )


def test_matching_ap_and_centre_error() -> None:
    frame = _frame([(0, 0, 100, 100), (200, 200, 260, 260)])
    perfect = ev.score_frame(
        [_det((2, 0, 100, 102), 0.9, dx=1.5), _det((200, 200, 262, 258), 0.8)], frame
    )
    assert perfect.hits == [True, True] and perfect.ap50() == pytest.approx(1.0)
    assert perfect.center_errors[0] == pytest.approx(
        np.hypot(2.5, 1.0)
    )  # box centre (51, 51) + 1.5 px vs (50, 50)
    # A confident false detection and a missed pad.
    worse = ev.score_frame([_det((400, 400, 450, 450), 0.95), _det((0, 0, 100, 100), 0.6)], frame)
    assert worse.hits == [False, True]
    assert worse.ap50() == pytest.approx(0.25)  # recall 0.5 reached at precision 0.5
    p, r, errors = worse.at(0.7)
    assert (p, r, errors) == (0.0, 0.0, [])
    # A duplicate on a matched pad is a false detection; one on a cut-off (ignored) pad counts for nothing.
    dup = ev.score_frame(
        [_det((0, 0, 100, 100), 0.9), _det((1, 1, 99, 99), 0.8)], _frame([(0, 0, 100, 100)])
    )
    assert dup.hits == [True, False]
    ignored = ev.score_frame([_det((500, 0, 560, 40), 0.9)], _frame([], ignore=[(498, 0, 565, 45)]))
    assert ignored.scores == [] and ignored.pads == 0


def test_folder_mode_with_yolo_labels(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    images, labels = tmp_path / "images", tmp_path / "labels"
    images.mkdir()
    labels.mkdir()
    img = np.full((400, 500, 3), 60, np.uint8)
    cv2.rectangle(img, (200, 150), (320, 270), (40, 40, 40), -1)  # a dark pad with a white H
    for x0, y0, x1, y1 in ((225, 173, 238, 247), (282, 173, 295, 247), (225, 204, 295, 216)):
        cv2.rectangle(img, (x0, y0), (x1, y1), (235, 235, 235), -1)
    cv2.imwrite(str(images / "pad.png"), img)
    (labels / "pad.txt").write_text("0 0.52 0.525 0.24 0.30\n")
    cv2.imwrite(str(images / "empty.jpg"), np.full((400, 500, 3), 90, np.uint8))
    assert (
        ev.main(["--detector", "classical", "--images", str(images), "--labels", str(labels)]) == 0
    )
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert {"ap50", "precision", "recall", "center_error_median_px"} <= result.keys()
    assert result["recall"] == 1.0 and result["precision"] == 1.0
    assert result["center_error_median_px"] < 3.0
    assert result["negative_frames"] == 1


def test_bad_labels_and_arguments(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "i").mkdir()
    (tmp_path / "l").mkdir()
    cv2.imwrite(str(tmp_path / "i" / "a.png"), np.zeros((50, 50, 3), np.uint8))
    (tmp_path / "l" / "a.txt").write_text("0 0.5 oops\n")
    assert (
        ev.main(
            [
                "--detector",
                "classical",
                "--images",
                str(tmp_path / "i"),
                "--labels",
                str(tmp_path / "l"),
            ]
        )
        == 2
    )
    assert "a.txt:1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        ev.main(["--images", str(tmp_path / "i")])


def test_a_region_scores_only_its_own_pads_and_false_detections() -> None:
    frame = _frame([(0, 0, 100, 100), (200, 200, 260, 260)])
    left = ev.score_frame(
        [
            _det((0, 0, 100, 100), 0.9),
            _det((200, 200, 260, 260), 0.8),
            _det((40, 300, 60, 320), 0.7),
        ],
        frame,
        in_region=lambda c: c[0] < 150,
    )
    # The right pad and its detection are outside: ignored; the false one on the left counts.
    assert (left.pads, left.hits) == (1, [True, False])
    right = ev.score_frame([_det((40, 300, 60, 320), 0.7)], frame, in_region=lambda c: c[0] >= 150)
    assert (right.pads, right.hits) == (1, [])


def test_view_bands_split_the_pads_by_their_angle_off_the_optical_axis() -> None:
    lens = CameraCalibration.load().model
    frames, found = [], []
    for i, (theta_deg, detected) in enumerate([(10, True), (40, True), (40, False), (60, True)]):
        t = math.radians(theta_deg)
        col, row = lens.ray_to_pixel(np.array([math.sin(t), 0.0, math.cos(t)]))
        box = (col - 15, row - 15, col + 15, row + 15)
        frame = _frame([box])
        frames.append(
            ev.LabelledFrame(frame.image, frame.boxes, frame.centers, frame.ignore, f"b{i}")
        )
        found.append([_det(box, 0.95)] if detected else [])

    class Replay:  # the frames' detections in order (the detector is not the subject here)
        def detect(self, image: np.ndarray) -> list[Detection]:
            return found.pop(0)

    result = ev.evaluate(Replay(), iter(frames), len(frames), 0.9, lens)  # type: ignore[arg-type]
    views = result["view_bands"]
    assert isinstance(views, dict)
    assert {k: (v["pads"], v["recall"]) for k, v in views.items()} == {
        "0-30 deg": (1, 1.0),
        "30-50 deg": (2, 0.5),
        "50-180 deg": (1, 1.0),
    }
    no_lens = ev.evaluate(Replay(), iter([]), 0, 0.9)  # type: ignore[arg-type]
    assert no_lens["view_bands"] == {}  # no lens, no split
