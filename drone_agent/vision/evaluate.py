"""Score a detector: precision, recall, AP@0.5, marker-centre error, per height band
and, where the lens is known, per view angle (the pad's centre off the optical axis).

    python -m drone_agent.vision.evaluate                         # held-out renders, the SSD
    python -m drone_agent.vision.evaluate --detector classical
    python -m drone_agent.vision.evaluate --images DIR --labels DIR   # your own photos

The held-out set is rendered from the ``eval`` split of :class:`SceneSampler`:
textures, pad designs, distractors and poses from seeds the training set
never used, in height bands over 1–15 m, with blur, brightness, noise and
JPEG changes, plus frames with no pad at all (false detections per 1000).
A detection is a hit when its box overlaps a pad's with IoU ≥ 0.5; the centre
error is between the detection's centre and the pad's projected centre.
``--images/--labels`` reads YOLO labels (``class cx cy w h``, normalised; one
file per image, same stem); there the centre is the label box's centre.
The last line is JSON: ``ap50``, ``precision``, ``recall``, ``center_error_median_px``…
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from drone_agent.vision.anchors import iou_matrix
from drone_agent.vision.dataset import SceneSampler
from drone_agent.vision.detectors import (
    DETECTOR_NAMES,
    Detection,
    Detector,
    add_ssd_model_options,
    make_detector,
    ssd_model_options,
)
from drone_agent.vision.detectors.ssd import SCORE_THRESHOLD
from drone_agent.vision.fisheye import CameraCalibration, FisheyeModel
from drone_agent.vision.progress import Progress

BANDS_M = ((1.0, 3.0), (3.0, 6.0), (6.0, 10.0), (10.0, 15.0))
#: Off the optical axis: straight below the vehicle, the rest of a level view, the fisheye's rim.
VIEW_BANDS_DEG = ((0.0, 30.0), (30.0, 50.0), (50.0, 180.0))
IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp")


@dataclass(frozen=True)
class LabelledFrame:
    image: np.ndarray
    boxes: np.ndarray  # (K, 4) px
    centers: np.ndarray  # (K, 2) px
    ignore: np.ndarray  # (J, 4) px
    band: str


@dataclass
class Tally:
    """Scored detections and pads of one band (or all)."""

    scores: list[float] = field(default_factory=list)
    hits: list[bool] = field(default_factory=list)
    center_errors: list[float] = field(default_factory=list)
    pads: int = 0
    frames: int = 0

    def add(self, other: Tally) -> None:
        self.scores += other.scores
        self.hits += other.hits
        self.center_errors += other.center_errors
        self.pads += other.pads
        self.frames += other.frames

    def ap50(self) -> float:
        """VOC all-point average precision of the precision/recall curve."""
        if self.pads == 0:
            return float("nan")
        order = np.argsort(-np.array(self.scores, float), kind="stable")
        hits = np.array(self.hits, bool)[order] if self.hits else np.zeros(0, bool)
        tp = np.cumsum(hits)
        fp = np.cumsum(~hits)
        recall = np.concatenate([[0.0], tp / self.pads, [tp[-1] / self.pads if len(tp) else 0.0]])
        precision = np.concatenate([[1.0], tp / np.maximum(tp + fp, 1), [0.0]])
        for i in range(len(precision) - 2, -1, -1):
            precision[i] = max(precision[i], precision[i + 1])
        return float(np.sum((recall[1:] - recall[:-1]) * precision[1:]))

    def at(self, threshold: float) -> tuple[float, float, list[float]]:
        """Precision, recall and the hits' centre errors at a score threshold."""
        sel = [i for i, s in enumerate(self.scores) if s >= threshold]
        tp = sum(self.hits[i] for i in sel)
        precision = tp / len(sel) if sel else 1.0
        recall = tp / self.pads if self.pads else float("nan")
        errors = [self.center_errors[i] for i in sel if self.hits[i]]
        return precision, recall, errors


def score_frame(
    detections: list[Detection],
    frame: LabelledFrame,
    in_region: Callable[[tuple[float, float]], bool] | None = None,
) -> Tally:
    """Greedy matching, best score first; detections on ignored (cut-off) pads count for nothing.

    ``in_region`` (of a centre pixel) scores one part of the image: pads centred outside it
    are ignored like cut-off ones, and a false detection counts only if centred inside it.
    """
    keep = [in_region is None or in_region((float(c[0]), float(c[1]))) for c in frame.centers]
    t = Tally(pads=sum(keep), frames=1)
    free = np.ones(len(frame.boxes), bool)
    for d in sorted(detections, key=lambda d: -d.score):
        box = np.array([d.box_px], np.float64)
        if len(frame.boxes):
            iou = iou_matrix(box, frame.boxes.astype(np.float64))[0]
            iou[~free] = 0.0
            j = int(np.argmax(iou))
            if iou[j] >= 0.5:
                free[j] = False
                if keep[j]:
                    t.scores.append(d.score)
                    t.hits.append(True)
                    t.center_errors.append(
                        float(np.hypot(*(np.array(d.center_px) - frame.centers[j])))
                    )
                continue
        if len(frame.ignore) and iou_matrix(box, frame.ignore.astype(np.float64))[0].max() >= 0.3:
            continue
        if in_region is not None and not in_region(d.center_px):
            continue
        t.scores.append(d.score)
        t.hits.append(False)
        t.center_errors.append(float("nan"))
    return t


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
            tallies.setdefault(frame.band, Tally()).add(score_frame(detections, frame))
            if frame.band != "no pad":
                for name, region in regions.items():
                    views.setdefault(name, Tally()).add(score_frame(detections, frame, region))
            bar.update()
    overall = Tally()
    bands: dict[str, dict[str, float]] = {}
    for name, t in tallies.items():
        if name == "no pad":
            continue
        overall.add(t)
        p, r, errors = t.at(threshold)
        bands[name] = {
            "frames": t.frames,
            "pads": t.pads,
            "ap50": round(t.ap50(), 4),
            "precision": round(p, 4),
            "recall": round(r, 4),
            "center_error_median_px": round(float(np.median(errors)), 3)
            if errors
            else float("nan"),
            "center_error_p90_px": round(float(np.percentile(errors, 90)), 3)
            if errors
            else float("nan"),
        }
    negatives = tallies.get("no pad", Tally())
    false_on_empty = sum(1 for s in negatives.scores if s >= threshold)
    sweep = {}
    sweep_points = {0.3, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, threshold}  # and the operating one
    for th in sorted(sweep_points):
        tp_, tr_, _ = overall.at(th)
        fp_empty = sum(1 for s in negatives.scores if s >= th)
        sweep[f"{th:g}"] = {
            "precision": round(tp_, 4),
            "recall": round(tr_, 4),
            "false_per_1000_negative_frames": round(1000.0 * fp_empty / negatives.frames, 2)
            if negatives.frames
            else None,
        }
    p, r, errors = overall.at(threshold)
    # False detections on frames with pads count against precision too; per-1000 uses pad-free frames.
    return {
        "ap50": round(overall.ap50(), 4),
        "precision": round(p, 4),
        "recall": round(r, 4),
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
    args = p.parse_args(argv)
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
            detector, frames, total, threshold, lens if isinstance(lens, FisheyeModel) else None
        )
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print_table(args.detector, result)
    print(json.dumps({"detector": args.detector, **result}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
