"""Choose the SSD's operating point: the threshold and the penalty for a box without the H's outline.

    python -m drone_agent.vision.lab.operating_point --seeds 0,1,2 --negatives 3000
    python -m drone_agent.vision.lab.operating_point --seeds 3 --negatives 3000   # check it

Runs the detector once per held-out frame (``evaluate``'s renders), keeps every
verified box with its score and, where its crop showed it, the H's outline, then
replays each point of the grid (``--factors`` × ``--thresholds``) on what it kept.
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

from drone_agent.vision.detectors import add_ssd_model_options, ssd_model_options
from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.detectors.ssd import SsdDetector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.lab.dataset import number_list, seed_list
from drone_agent.vision.lab.evaluate import BANDS_M, LabelledFrame, rendered_frames, score_frame
from drone_agent.vision.lab.progress import Progress

FACTORS = (0.8, 0.85, 0.9, 0.95, 1.0)
THRESHOLDS = tuple(round(0.8 + 0.01 * k, 2) for k in range(19))  # 0.80 .. 0.98


@dataclass
class PointTally:
    hits: int = 0
    pads: int = 0
    false_on_empty: int = 0
    empty_frames: int = 0


def replay(
    detector: SsdDetector,
    kept: list[tuple[LabelledFrame, list[Detection]]],
    factors: tuple[float, ...],
    thresholds: tuple[float, ...],
) -> dict[tuple[float, float], PointTally]:
    """Recall and false detections at every point, from the verified boxes of each frame."""
    out: dict[tuple[float, float], PointTally] = {}
    for factor in factors:
        for threshold in thresholds:
            t = out.setdefault((factor, threshold), PointTally())
            for frame, verified in kept:
                detections = detector.operate(verified, factor, threshold)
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


def choose(
    per_seed: dict[int, dict[tuple[float, float], PointTally]],
    max_false_per_1000: float,
    confidence: float = 0.0,
) -> tuple[float, float] | None:
    """The point with the most recall on its worst seed whose false detections stay in bounds on
    every seed and, with ``confidence`` > 0, whose pooled count's upper bound does too (ties: the
    higher threshold)."""
    best: tuple[float, tuple[float, float]] | None = None
    points = next(iter(per_seed.values())).keys()
    for point in sorted(points, key=lambda p: (p[1], p[0])):
        tallies = [seed[point] for seed in per_seed.values()]
        if any(
            1000.0 * t.false_on_empty > max_false_per_1000 * max(1, t.empty_frames) for t in tallies
        ):
            continue
        if confidence > 0.0:
            false = sum(t.false_on_empty for t in tallies)
            frames = max(1, sum(t.empty_frames for t in tallies))
            if 1000.0 * poisson_upper_bound(false, confidence) > max_false_per_1000 * frames:
                continue
        recall = min(t.hits / t.pads if t.pads else 0.0 for t in tallies)
        if best is None or recall >= best[0]:
            best = (recall, point)
    return best[1] if best is not None else None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--seeds", type=seed_list, default=[0, 1, 2], help="held-out set seeds")
    add_ssd_model_options(p, allow_no_verifier=False)
    p.add_argument("--per-band", type=int, default=250, help="frames with a pad per height band")
    p.add_argument("--negatives", type=int, default=3000, help="frames without a pad per seed")
    p.add_argument("--factors", type=number_list, default=FACTORS, help="e.g. 0.85,0.9,1")
    p.add_argument("--thresholds", type=number_list, default=THRESHOLDS, help="e.g. 0.85,0.89")
    p.add_argument("--max-false-per-1000", type=float, default=1.0)
    p.add_argument(
        "--confidence",
        type=float,
        default=0.95,
        help="the pooled false-detection count's upper bound at this confidence must be within "
        "the target too (0: the counts alone)",
    )
    args = p.parse_args(argv)
    if not 0.0 <= args.confidence < 1.0:
        p.error("--confidence must be within [0, 1)")
    if args.per_band < 1 or args.negatives < 1:
        p.error("--per-band and --negatives must be at least 1")
    if not all(0.0 < f <= 1.0 for f in args.factors) or not all(
        0.0 < t < 1.0 for t in args.thresholds
    ):
        p.error("factors must be within (0, 1] and thresholds within (0, 1)")
    if args.verifier == "none":
        p.error("the operating point is the verifier's: --verifier none has none")
    options = {"lens": CameraCalibration.load().model, **ssd_model_options(args)}
    # Keep every box a grid point could accept: the replay applies the real cut.
    floor = min(args.thresholds) * min(args.factors)
    try:
        detector = SsdDetector(score_threshold=floor, **options)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    per_seed: dict[int, dict[tuple[float, float], PointTally]] = {}
    total = len(args.seeds) * (args.per_band * len(BANDS_M) + args.negatives)
    with Progress(total, "detect") as bar:
        for seed in args.seeds:
            kept = []
            for frame in rendered_frames(seed, args.per_band, args.negatives):
                kept.append((frame, detector.verified(frame.image)))
                bar.update()
            per_seed[seed] = replay(detector, kept, args.factors, args.thresholds)
    chosen = choose(per_seed, args.max_false_per_1000, args.confidence)
    grid = []
    print(
        f"{'factor':>6} {'thresh':>6}  " + "  ".join(f"seed {s}: recall false" for s in args.seeds)
    )
    for factor, threshold in sorted(per_seed[args.seeds[0]]):
        seeds: dict[str, dict[str, float]] = {}
        cells = []
        for seed in args.seeds:
            t = per_seed[seed][(factor, threshold)]
            recall = t.hits / t.pads if t.pads else float("nan")
            seeds[str(seed)] = {
                "recall": round(recall, 4),
                "false_detections": t.false_on_empty,
                "empty_frames": t.empty_frames,
            }
            cells.append(f"{recall:>14.3f} {t.false_on_empty:>5d}")
        mark = "  <- chosen" if (factor, threshold) == chosen else ""
        print(f"{factor:>6.2f} {threshold:>6.2f}  " + "  ".join(cells) + mark)
        grid.append({"factor": factor, "threshold": threshold, "seeds": seeds})
    if chosen is None:
        print(
            f"no point keeps false detections within {args.max_false_per_1000:g} per 1000 "
            f"(at {args.confidence:g} confidence)"
        )
    else:
        print(f"chosen: no_h_shape_factor {chosen[0]:g}, score_threshold {chosen[1]:g}")
    print(
        json.dumps(
            {
                "chosen": None
                if chosen is None
                else {"no_h_shape_factor": chosen[0], "score_threshold": chosen[1]},
                "seeds": args.seeds,
                "negatives": args.negatives,
                "max_false_per_1000": args.max_false_per_1000,
                "confidence": args.confidence,
                "grid": grid,
            }
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
