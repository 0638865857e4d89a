"""Score a detector: precision, recall, AP@0.5, marker-centre error, per height band
and, where the lens is known, per view angle (the pad's centre off the optical axis).

    python -m drone_agent.vision.lab.evaluate                         # held-out renders, the SSD
    python -m drone_agent.vision.lab.evaluate --detector classical
    python -m drone_agent.vision.lab.evaluate --images DIR --labels DIR   # your own photos

The held-out set is rendered from the ``eval`` split of :class:`SceneSampler`:
textures, pad designs, distractors and poses from seeds the training set
never used, in height bands over 1–15 m, with blur, brightness, noise and
JPEG changes, plus frames with no pad at all (false detections per 1000).
A detection is a hit when its box overlaps a pad's with IoU ≥ 0.5; the centre
error is between the detection's centre and the pad's projected centre. Beside
that, the centre is scored as the landing uses it (:mod:`~drone_agent.vision.lab.scoring`):
a centre hit lies within ``--center-fraction`` (0.2) × the pad's larger side of
its centre: ``center_recall`` and ``center_precision`` at the operating threshold,
``center_ap`` over all scores.
``--images/--labels`` reads YOLO labels (``class cx cy w h``, normalised; one
file per image, same stem), images of any size; there the centre is the label
box's centre, and without ``--calibration`` the photos are taken as pinhole ones
(the image plane as it is).
The last line is JSON: ``ap50``, ``precision``, ``recall``, ``center_recall``,
``center_precision``, ``center_ap``, ``center_error_median_px``…
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import cv2
import numpy as np

from drone_agent.vision.detectors import (
    DETECTOR_NAMES,
    Detector,
    add_ssd_model_options,
    make_detector,
    ssd_model_options,
)
from drone_agent.vision.detectors.ssd import SCORE_THRESHOLD
from drone_agent.vision.fisheye import CameraCalibration, FisheyeModel
from drone_agent.vision.lab.dataset import SceneSampler
from drone_agent.vision.lab.progress import Progress
from drone_agent.vision.lab.scoring import CENTER_FRACTION, LabelledFrame, Tally, score_frame

BANDS_M = ((1.0, 3.0), (3.0, 6.0), (6.0, 10.0), (10.0, 15.0))
#: Off the optical axis: straight below the vehicle, the rest of a level view, the fisheye's rim.
VIEW_BANDS_DEG = ((0.0, 30.0), (30.0, 50.0), (50.0, 180.0))
IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp")


def rendered_frames(seed: int, per_band: int, negatives: int) -> Iterator[LabelledFrame]:
    """The held-out set: ``per_band`` frames per height band with a pad, then ``negatives`` without."""
    sampler = SceneSampler(CameraCalibration.load(), seed=seed, split="eval")
    rng = np.random.default_rng(seed)
    index = 0
    for lo, hi in BANDS_M:
        band = f"{lo:g}-{hi:g} m"
        n = 0
        while n < per_band:
            s = sampler.sample(index, with_marker=True, height_m=float(rng.uniform(lo, hi)))
            index += 1
            if len(s.boxes) == 0:
                continue  # every pad ended up out of view: redraw
            n += 1
            yield LabelledFrame(s.image, s.boxes, s.centers, s.ignore, band)
    for _ in range(negatives):
        s = sampler.sample(index, with_marker=False, height_m=float(rng.uniform(1.0, 15.0)))
        index += 1
        yield LabelledFrame(s.image, s.boxes, s.centers, s.ignore, "no pad")


def folder_frames(images: Path, labels: Path) -> Iterator[LabelledFrame]:
    """Images with YOLO labels (a missing label file means no pad)."""
    paths = sorted(p for p in images.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not paths:
        raise ValueError(f"no images in {images}")
    for p in paths:
        image = cv2.imread(str(p), cv2.IMREAD_COLOR)
        if image is None:
            raise ValueError(f"cannot read image {p}")
        h, w = image.shape[:2]
        boxes = []
        label = labels / (p.stem + ".txt")
        if label.exists():
            for n, line in enumerate(label.read_text().splitlines(), 1):
                if not line.strip():
                    continue
                try:
                    _, cx, cy, bw, bh = (float(v) for v in line.split()[:5])
                except ValueError as exc:
                    raise ValueError(f"{label}:{n}: expected 'class cx cy w h'") from exc
                boxes.append(
                    ((cx - bw / 2) * w, (cy - bh / 2) * h, (cx + bw / 2) * w, (cy + bh / 2) * h)
                )
        b = np.array(boxes, np.float64).reshape(-1, 4)
        yield LabelledFrame(
            image, b, (b[:, :2] + b[:, 2:]) / 2, np.zeros((0, 4)), "all" if len(b) else "no pad"
        )


def view_angle_deg(lens: FisheyeModel, center_px: tuple[float, float]) -> float:
    """Angle between the optical axis and the ray through a pixel."""
    ray = lens.pixel_to_ray(center_px[0], center_px[1])
    return math.degrees(math.acos(float(np.clip(ray[2], -1.0, 1.0))))


def _view_region(
    lens: FisheyeModel, lo_deg: float, hi_deg: float
) -> Callable[[tuple[float, float]], bool]:
    return lambda center: lo_deg <= view_angle_deg(lens, center) < hi_deg


def evaluate(
    detector: Detector,
    frames: Iterator[LabelledFrame],
    total: int,
    threshold: float,
    lens: FisheyeModel | None = None,
    center_fraction: float = CENTER_FRACTION,
) -> dict[str, object]:
    """The figures over all pad frames, per height band and, given the lens, per view angle."""
    tallies: dict[str, Tally] = {}
    views: dict[str, Tally] = {}
    regions = (
        {f"{lo:g}-{hi:g} deg": _view_region(lens, lo, hi) for lo, hi in VIEW_BANDS_DEG}
        if lens is not None
        else {}
    )
    with Progress(total, "evaluate") as bar:
        for frame in frames:
            detections = detector.detect(frame.image)
            tallies.setdefault(frame.band, Tally()).add(
                score_frame(detections, frame, center_fraction=center_fraction)
            )
            if frame.band != "no pad":
                for name, region in regions.items():
                    views.setdefault(name, Tally()).add(
                        score_frame(detections, frame, region, center_fraction)
                    )
            bar.update()
    overall = Tally()
    bands: dict[str, dict[str, float]] = {}
    for name, t in tallies.items():
        if name == "no pad":
            continue
        overall.add(t)
        p, r, errors = t.at(threshold)
        cp, cr = t.center_at(threshold)
        bands[name] = {
            "frames": t.frames,
            "pads": t.pads,
            "ap50": round(t.ap50(), 4),
            "precision": round(p, 4),
            "recall": round(r, 4),
            "center_ap": round(t.center_ap(), 4),
            "center_precision": round(cp, 4),
            "center_recall": round(cr, 4),
            "center_error_median_px": round(float(np.median(errors)), 3)
            if errors
            else float("nan"),
            "center_error_p90_px": round(float(np.percentile(errors, 90)), 3)
            if errors
            else float("nan"),
        }
    negatives = tallies.get("no pad", Tally())
    # The centre figures count the false detections on pad-free frames too: a photo of the
    # floor beside the pad is where a real camera's look-alikes are.
    centred = Tally()
    centred.add(overall)
    centred.add(negatives)
    false_on_empty = sum(1 for s in negatives.scores if s >= threshold)
    sweep = {}
    sweep_points = {0.3, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, threshold}  # and the operating one
    for th in sorted(sweep_points):
        tp_, tr_, _ = overall.at(th)
        cp_, cr_ = centred.center_at(th)
        fp_empty = sum(1 for s in negatives.scores if s >= th)
        sweep[f"{th:g}"] = {
            "precision": round(tp_, 4),
            "recall": round(tr_, 4),
            "center_precision": round(cp_, 4),
            "center_recall": round(cr_, 4),
            "false_per_1000_negative_frames": round(1000.0 * fp_empty / negatives.frames, 2)
            if negatives.frames
            else None,
        }
    p, r, errors = overall.at(threshold)
    cp, cr = centred.center_at(threshold)
    # False detections on frames with pads count against precision too; per-1000 uses pad-free frames.
    return {
        "ap50": round(overall.ap50(), 4),
        "precision": round(p, 4),
        "recall": round(r, 4),
        "center_ap": round(centred.center_ap(), 4),
        "center_precision": round(cp, 4),
        "center_recall": round(cr, 4),
        "center_fraction": center_fraction,
        "center_error_median_px": round(float(np.median(errors)), 3) if errors else float("nan"),
        "center_error_p90_px": round(float(np.percentile(errors, 90)), 3)
        if errors
        else float("nan"),
        "negative_frames": negatives.frames,
        "false_per_1000_negative_frames": round(1000.0 * false_on_empty / negatives.frames, 2)
        if negatives.frames
        else None,
        "score_threshold": threshold,
        "bands": bands,
        "view_bands": {
            name: {
                "pads": t.pads,
                "ap50": round(t.ap50(), 4),
                "recall": round(t.at(threshold)[1], 4),
            }
            for name, t in views.items()
        },
        "thresholds": sweep,
    }


def print_table(detector: str, result: dict[str, object]) -> None:
    print(f"detector: {detector}, score threshold {result['score_threshold']}")
    print(
        f"{'band':>10} {'frames':>7} {'pads':>6} {'AP@0.5':>7} {'prec':>6} {'recall':>6} {'ctr med px':>10} {'ctr p90 px':>10}"
    )
    bands = result["bands"]
    assert isinstance(bands, dict)
    for name, b in bands.items():
        print(
            f"{name:>10} {b['frames']:>7} {b['pads']:>6} {b['ap50']:>7.4f} {b['precision']:>6.3f} {b['recall']:>6.3f} "
            f"{b['center_error_median_px']:>10.2f} {b['center_error_p90_px']:>10.2f}"
        )
    print(
        f"{'all':>10} {'':>7} {'':>6} {result['ap50']:>7.4f} {result['precision']:>6.3f} {result['recall']:>6.3f} "
        f"{result['center_error_median_px']:>10.2f} {result['center_error_p90_px']:>10.2f}"
    )
    views = result["view_bands"]
    assert isinstance(views, dict)
    if views:
        print(f"{'view angle':>10} {'':>7} {'pads':>6} {'AP@0.5':>7} {'':>6} {'recall':>6}")
        for name, v in views.items():
            print(
                f"{name:>10} {'':>7} {v['pads']:>6} {v['ap50']:>7.4f} {'':>6} {v['recall']:>6.3f}"
            )
    print(
        f"centre (within {result['center_fraction']:g} of the pad's side): recall "
        f"{result['center_recall']:.3f}, precision {result['center_precision']:.3f}, "
        f"AP {result['center_ap']:.4f}"
    )
    if result["negative_frames"]:
        print(
            f"false detections per 1000 frames without a pad: {result['false_per_1000_negative_frames']} ({result['negative_frames']} frames)"
        )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--detector", choices=DETECTOR_NAMES, default="ssd")
    add_ssd_model_options(p)
    p.add_argument("--seed", type=int, default=0, help="held-out set seed")
    p.add_argument("--per-band", type=int, default=250, help="frames with a pad per height band")
    p.add_argument("--negatives", type=int, default=1000, help="frames without a pad")
    p.add_argument(
        "--threshold",
        type=float,
        help=f"operating score threshold (default: the detector's own, {SCORE_THRESHOLD} SSD / 0.3 "
        "classical)",
    )
    p.add_argument("--images", type=Path, help="folder of images to score instead of renders")
    p.add_argument("--labels", type=Path, help="folder of YOLO label files for --images")
    p.add_argument(
        "--calibration",
        type=Path,
        help="fisheye calibration of the camera that took --images: centres are then taken on "
        "the undistorted plane, as in flight (default: none, the image plane)",
    )
    p.add_argument(
        "--center-fraction",
        type=float,
        default=CENTER_FRACTION,
        help="a centre hit lies within this fraction of the pad's larger side of its centre",
    )
    args = p.parse_args(argv)
    if not 0.0 < args.center_fraction <= 1.0:
        p.error("--center-fraction must be in (0, 1]")
    if (args.images is None) != (args.labels is None):
        p.error("--images and --labels go together")
    if args.per_band < 1 or args.negatives < 0:
        p.error("--per-band must be at least 1 and --negatives at least 0")
    options: dict[str, object] = {}
    threshold = (
        args.threshold
        if args.threshold is not None
        else (SCORE_THRESHOLD if args.detector == "ssd" else 0.3)
    )
    if args.detector == "ssd":
        options["score_threshold"] = 0.05  # keep low scores for the precision/recall curve
        options.update(ssd_model_options(args))
    else:
        options["min_score"] = 0.0
    try:
        # The renders are through the project's lens; an operator's photos through theirs.
        if args.images is None:
            options["lens"] = CameraCalibration.load().model
        elif args.calibration is not None:
            options["lens"] = CameraCalibration.load(args.calibration).model
        detector = make_detector(args.detector, **options)
        if args.images is not None:
            if not args.images.is_dir() or not args.labels.is_dir():
                p.error("--images and --labels must be folders")
            total = sum(1 for f in args.images.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES)
            frames = folder_frames(args.images, args.labels)
        else:
            total = args.per_band * len(BANDS_M) + args.negatives
            frames = rendered_frames(args.seed, args.per_band, args.negatives)
        lens = options.get("lens")
        result = evaluate(
            detector,
            frames,
            total,
            threshold,
            lens if isinstance(lens, FisheyeModel) else None,
            args.center_fraction,
        )
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print_table(args.detector, result)
    print(json.dumps({"detector": args.detector, **result}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
