"""The SSD's operating point: a second test's confirmation multiplies a verified box's odds."""

from __future__ import annotations

import numpy as np
import pytest

from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.detectors.operating_point import OperatingPoint
from drone_agent.vision.detectors.ssd import SsdDetector

BOX = (10.0, 10.0, 50.0, 50.0)
OUTLINE = np.array([[20.0, 20.0], [40.0, 20.0], [40.0, 40.0], [20.0, 40.0]])


def _box(p: float, proposal: float | None = None, outline: np.ndarray | None = None) -> Detection:
    return Detection(BOX, (30.0, 30.0), p, outline, "ssd", proposal)


def test_only_a_confirmed_box_has_its_odds_multiplied() -> None:
    point = OperatingPoint(threshold=0.99, confirmed_odds=5.0, confirming_proposal=0.35)
    assert point.score(_box(0.96)) == 0.96  # nothing confirms it
    assert point.score(_box(0.96, proposal=0.34)) == 0.96  # the network is not sure enough
    boosted = 5 * 24 / (1 + 5 * 24)  # odds 24 -> 120
    assert point.score(_box(0.96, proposal=0.35)) == pytest.approx(boosted)
    assert point.score(_box(0.96, outline=OUTLINE)) == pytest.approx(boosted)
    assert point.score(_box(1.0, proposal=0.9)) == 1.0
    assert point.score(_box(0.0, proposal=0.9)) == 0.0


def test_the_least_probability_is_where_a_confirmed_box_reaches_the_threshold() -> None:
    point = OperatingPoint(threshold=0.99, confirmed_odds=5.0, confirming_proposal=0.35)
    least = point.least_probability
    assert least == pytest.approx(0.99 / (0.99 + 5 * 0.01))
    assert point.score(_box(least + 1e-6, outline=OUTLINE)) >= point.threshold
    assert point.score(_box(least - 1e-4, outline=OUTLINE)) < point.threshold
    assert OperatingPoint(0.98, 1.0, 0.35).least_probability == pytest.approx(0.98)


@pytest.mark.parametrize(
    ("threshold", "odds", "proposal"), [(1.0, 2.0, 0.3), (0.98, 0.5, 0.3), (0.98, 2.0, 1.5)]
)
def test_a_point_out_of_range_is_refused(threshold: float, odds: float, proposal: float) -> None:
    with pytest.raises(ValueError, match="must be"):
        OperatingPoint(threshold, odds, proposal)


def test_the_detector_confirms_nothing_without_its_verifier() -> None:
    # The network's score is then the box's score: it cannot confirm itself.
    detector = SsdDetector(verifier_path=None, score_threshold=0.9)
    assert detector.point.confirmed_odds == 1.0
    assert detector.point.score(_box(0.92, proposal=0.92)) == 0.92
    assert SsdDetector().point == OperatingPoint()


def _at(box: tuple[float, float, float, float], p: float) -> Detection:
    return Detection(box, ((box[0] + box[2]) / 2, (box[1] + box[3]) / 2), p, None, "ssd", 0.2)


@pytest.mark.parametrize("outlined", [{0, 1, 2}, {1, 2}, set()])
def test_the_h_is_fitted_only_on_boxes_that_can_still_be_kept(outlined: set[int]) -> None:
    """Refining lazily gives what refining every box first gives: here two boxes of one pad
    (IoU 0.8) and a pad apart, all under the threshold until an outline confirms them."""
    detector = SsdDetector()
    pad, same_pad, apart = (
        (10.0, 10.0, 50.0, 50.0),
        (12.0, 10.0, 52.0, 50.0),
        (200.0, 200.0, 240.0, 240.0),
    )
    verified = [_at(pad, 0.95), _at(same_pad, 0.93), _at(apart, 0.90)]
    fitted: list[int] = []

    def refine(d: Detection) -> Detection:
        i = next(k for k, v in enumerate(verified) if v.box_px == d.box_px)
        fitted.append(i)
        return Detection(
            d.box_px, d.center_px, d.score, OUTLINE if i in outlined else None, "ssd", 0.2
        )

    lazily = detector.operate(verified, detector.point, refine)
    fitted_lazily = list(fitted)
    assert lazily == detector.operate([refine(d) for d in verified], detector.point)
    point = detector.point
    expected = {  # the pad's best confirmed box (the first, else the second) and the one apart
        frozenset({0, 1, 2}): [
            pytest.approx(point.boosted(0.95)),
            pytest.approx(point.boosted(0.90)),
        ],
        frozenset({1, 2}): [pytest.approx(point.boosted(0.93)), pytest.approx(point.boosted(0.90))],
        frozenset(): [],
    }[frozenset(outlined)]
    assert [d.score for d in lazily] == expected
    # The second box of the pad is fitted only where the first one's outline did not confirm it.
    assert fitted_lazily == ([0, 2] if 0 in outlined else [0, 1, 2])
