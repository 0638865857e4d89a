"""Choose the SSD's operating point: the threshold and what a second test's confirmation adds.

    python -m drone_agent.vision.lab.operating_point --seeds 0,1,2,3 --negatives 3000
    python -m drone_agent.vision.lab.evaluate --seed 4 --negatives 3000   # check it

Runs the detector once per held-out frame (``evaluate``'s renders), keeps every
verified box with its probability, the network's score and, where its crop showed it,
the H's outline, then replays each point of the grid (``--thresholds`` ×
``--confirmed-odds`` × ``--confirming-proposals``, see
:mod:`drone_agent.vision.detectors.operating_point`) on what it kept.
The chosen point is the one with the most recall (the worst seed's) among those
whose false detections on frames without a pad stay within ``--max-false-per-1000``
on every seed and, pooled over the seeds, with ``--confidence`` (0.95): the count's
one-sided Poisson upper bound must be within the target too, since a handful of
false detections in a few thousand frames cannot tell 0.7 per 1000 from 1.5 (0 in
9 000 frames bounds the rate at 0.33 per 1000, 3 at 0.86, 4 at 1.02). The last line
is JSON: ``chosen`` and the whole grid.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from typing import Any

from drone_agent.vision.detectors import add_ssd_model_options, ssd_model_options
from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.detectors.operating_point import OperatingPoint
from drone_agent.vision.detectors.ssd import SsdDetector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.lab.dataset import number_list, seed_list
from drone_agent.vision.lab.evaluate import BANDS_M, LabelledFrame, rendered_frames, score_frame
from drone_agent.vision.lab.progress import Progress

THRESHOLDS = (0.97, 0.975, 0.98, 0.985, 0.99)
CONFIRMED_ODDS = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)  # 1.0: no confirmation
CONFIRMING_PROPOSALS = (0.25, 0.3, 0.35, 0.4, 0.5, 1.0)  # 1.0: only the outline confirms


@dataclass
class PointTally:
    hits: int = 0
    pads: int = 0
    false_on_empty: int = 0
    empty_frames: int = 0


def grid(
    thresholds: tuple[float, ...], odds: tuple[float, ...], proposals: tuple[float, ...]
) -> list[OperatingPoint]:
    return [
        OperatingPoint(t, k, c)
        for t in sorted(thresholds)
        for k in sorted(odds)
        for c in sorted(proposals)
    ]


def replay(
    detector: SsdDetector,
    kept: list[tuple[LabelledFrame, list[Detection]]],
    points: list[OperatingPoint],
) -> dict[OperatingPoint, PointTally]:
    """Recall and false detections at every point, from the verified boxes of each frame."""
    out: dict[OperatingPoint, PointTally] = {}
    for point in points:
        t = out.setdefault(point, PointTally())
        for frame, verified in kept:
            detections = detector.operate(verified, point)
            if frame.band == "no pad":
                t.empty_frames += 1
                t.false_on_empty += len(detections)
            else:
                s = score_frame(detections, frame)
                t.hits += sum(s.hits)
                t.pads += s.pads
    return out


def poisson_upper_bound(count: int, confidence: float) -> float:
    """The one-sided upper confidence bound of a Poisson mean seen as ``count`` events."""
    alpha = 1.0 - confidence

    def cdf(mean: float) -> float:  # P(X <= count), summed in log space
        return sum(
            math.exp(k * math.log(mean) - mean - math.lgamma(k + 1)) for k in range(count + 1)
        )

    lo, hi = 0.0, count + 10.0 * math.sqrt(count + 1.0) + 10.0
    for _ in range(100):  # the cdf falls as the mean grows: bisect for cdf = alpha
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if cdf(mid) > alpha else (lo, mid)
    return hi


def within_bounds(
    tallies: list[PointTally], max_false_per_1000: float, confidence: float = 0.0
) -> bool:
    """False detections within the bound on every seed and, with ``confidence`` > 0, the
    pooled count's upper bound within it too."""
    if any(
        1000.0 * t.false_on_empty > max_false_per_1000 * max(1, t.empty_frames) for t in tallies
    ):
        return False
    if confidence > 0.0:
        false = sum(t.false_on_empty for t in tallies)
        frames = max(1, sum(t.empty_frames for t in tallies))
        return 1000.0 * poisson_upper_bound(false, confidence) <= max_false_per_1000 * frames
    return True


def choose(
    per_seed: dict[int, dict[OperatingPoint, PointTally]],
    max_false_per_1000: float,
    confidence: float = 0.0,
) -> OperatingPoint | None:
    """The point with the most recall on its worst seed among those within bounds
    (``within_bounds``); ties: the higher threshold, then the smaller odds, then the higher
    proposal score, the stricter point."""
    best: tuple[float, OperatingPoint] | None = None
    points = next(iter(per_seed.values())).keys()
    strict_last = sorted(
        points, key=lambda p: (p.threshold, -p.confirmed_odds, p.confirming_proposal)
    )
    for point in strict_last:
        tallies = [seed[point] for seed in per_seed.values()]
        if not within_bounds(tallies, max_false_per_1000, confidence):
            continue
        recall = min(t.hits / t.pads if t.pads else 0.0 for t in tallies)
        if best is None or recall >= best[0]:
            best = (recall, point)
    return best[1] if best is not None else None


def _point_json(point: OperatingPoint) -> dict[str, float]:
    return {
        "threshold": point.threshold,
        "confirmed_odds": point.confirmed_odds,
        "confirming_proposal": point.confirming_proposal,
    }


def print_table(
    rows: list[dict[str, Any]], seeds: list[int], chosen: OperatingPoint | None, show: int
) -> None:
    """The ``show`` points within bounds of most worst-seed recall, then those out of bounds
    that find more (what the bound costs)."""
    chosen_row = None if chosen is None else _point_json(chosen)

    def worst(row: dict[str, Any]) -> float:
        return min(row["seeds"][str(s)]["recall"] for s in seeds)

    ranked = sorted(rows, key=lambda r: -worst(r))
    inside = [r for r in ranked if r["within_bounds"]][:show]
    best = worst(inside[0]) if inside else -1.0
    shown = inside + [r for r in ranked if not r["within_bounds"] and worst(r) > best][:5]
    print(
        f"{'thresh':>6} {'odds':>5} {'prop':>5}  "
        + "  ".join(f"seed {s}: recall false" for s in seeds)
    )
    for r in shown:
        cells = "  ".join(
            f"{r['seeds'][str(s)]['recall']:>14.3f} {r['seeds'][str(s)]['false_detections']:>5d}"
            for s in seeds
        )
        mark = "" if r["within_bounds"] else "  (out of bounds)"
        if chosen_row and all(r[k] == v for k, v in chosen_row.items()):
            mark = "  <- chosen"
        print(
            f"{r['threshold']:>6.3f} {r['confirmed_odds']:>5.2f} {r['confirming_proposal']:>5.2f}  "
            f"{cells}{mark}"
        )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--seeds", type=seed_list, default=[0, 1, 2, 3], help="held-out set seeds")
    add_ssd_model_options(p, allow_no_verifier=False)
    p.add_argument("--per-band", type=int, default=250, help="frames with a pad per height band")
    p.add_argument("--negatives", type=int, default=3000, help="frames without a pad per seed")
    p.add_argument("--thresholds", type=number_list, default=THRESHOLDS, help="e.g. 0.97,0.98")
    p.add_argument(
        "--confirmed-odds",
        type=number_list,
        default=CONFIRMED_ODDS,
        help="odds multipliers of a confirmed box, e.g. 1,2 (1: no confirmation)",
    )
    p.add_argument(
        "--confirming-proposals",
        type=number_list,
        default=CONFIRMING_PROPOSALS,
        help="the network's least score that confirms a box, e.g. 0.3,0.5 (1: only the outline)",
    )
    p.add_argument("--max-false-per-1000", type=float, default=1.0)
    p.add_argument(
        "--confidence",
        type=float,
        default=0.95,
        help="the pooled false-detection count's upper bound at this confidence must be within "
        "the target too (0: the counts alone)",
    )
    p.add_argument("--show", type=int, default=15, help="rows of the table (the JSON has all)")
    args = p.parse_args(argv)
    if not 0.0 <= args.confidence < 1.0:
        p.error("--confidence must be within [0, 1)")
    if args.per_band < 1 or args.negatives < 1:
        p.error("--per-band and --negatives must be at least 1")
    if args.verifier == "none":
        p.error("the operating point is the verifier's: --verifier none has none")
    try:
        points = grid(args.thresholds, args.confirmed_odds, args.confirming_proposals)
    except ValueError as exc:
        p.error(str(exc))
    options = {"lens": CameraCalibration.load().model, **ssd_model_options(args)}
    # Keep every box a grid point could accept: the replay applies the real cut.
    loosest = min(points, key=lambda q: q.least_probability)
    try:
        detector = SsdDetector(
            score_threshold=loosest.threshold, confirmed_odds=loosest.confirmed_odds, **options
        )
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    per_seed: dict[int, dict[OperatingPoint, PointTally]] = {}
    total = len(args.seeds) * (args.per_band * len(BANDS_M) + args.negatives)
    with Progress(total, "detect") as bar:
        for seed in args.seeds:
            kept = []
            for frame in rendered_frames(seed, args.per_band, args.negatives):
                kept.append((frame, detector.verified(frame.image)))
                bar.update()
            per_seed[seed] = replay(detector, kept, points)
    chosen = choose(per_seed, args.max_false_per_1000, args.confidence)
    rows = []
    for point in points:
        seeds: dict[str, dict[str, float]] = {}
        for seed in args.seeds:
            t = per_seed[seed][point]
            seeds[str(seed)] = {
                "recall": round(t.hits / t.pads if t.pads else float("nan"), 4),
                "false_detections": t.false_on_empty,
                "empty_frames": t.empty_frames,
            }
        tallies = [per_seed[seed][point] for seed in args.seeds]
        within = within_bounds(tallies, args.max_false_per_1000, args.confidence)
        rows.append({**_point_json(point), "within_bounds": within, "seeds": seeds})
    print_table(rows, args.seeds, chosen, args.show)
    if chosen is None:
        print(
            f"no point keeps false detections within {args.max_false_per_1000:g} per 1000 "
            f"(at {args.confidence:g} confidence)"
        )
    else:
        print(
            f"chosen: threshold {chosen.threshold:g}, confirmed odds {chosen.confirmed_odds:g}, "
            f"confirming proposal {chosen.confirming_proposal:g}"
        )
    print(
        json.dumps(
            {
                "chosen": None if chosen is None else _point_json(chosen),
                "seeds": args.seeds,
                "negatives": args.negatives,
                "max_false_per_1000": args.max_false_per_1000,
                "confidence": args.confidence,
                "grid": rows,
            }
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
