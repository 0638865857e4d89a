"""Vision speed: detect + geolocate on 900 x 720 frames, one core, SSD and classical.

Frames are rendered (held-out split) at heights over 1–15 m, a third of
them without a pad, with blur, brightness and noise; they are rendered
first, so only detection as the agent runs it (``Detector.sight``: resize,
onnxruntime on one thread, NMS, the verifier, centre refinement, and the
candidates of a frame without a detection) and the geolocation of the best
detection are timed, overall and per band of height: close up (1–3 m, the
landing's last metres) the pad's box is largest and its crops cost the most.
OpenCV is limited to one thread too. Target: the SSD at ≥ 30 FPS, the camera's
rate, so no frame is dropped.

    .venv/bin/python -m benchmarks.vision_bench [--frames 150] [--model M] [--verifier V]

Prints a table and ends with one JSON line (``ssd_fps``, ``classical_fps``, and
``ssd_fps_by_height``: the SSD's rate in each band, whose least must reach the target too).
"""

from __future__ import annotations

import argparse
import json
import time

import cv2
import numpy as np

from drone_agent.vision.dataset import SceneSampler
from drone_agent.vision.detectors import (
    Detector,
    add_ssd_model_options,
    make_detector,
    ssd_model_options,
)
from drone_agent.vision.evaluate import BANDS_M
from drone_agent.vision.fisheye import CameraCalibration, rotation_from_rpy
from drone_agent.vision.geolocate import GeolocationError, marker_ned
from drone_agent.vision.progress import Progress


def frames(n: int, seed: int) -> tuple[list[np.ndarray], np.ndarray]:
    """``n`` frames and the height (m) each was rendered from."""
    sampler = SceneSampler(CameraCalibration.load(), seed=seed, split="eval", pool_size=8)
    rng = np.random.default_rng(seed)
    out, heights = [], []
    with Progress(n, "render") as bar:
        for i in range(n):
            heights.append(float(rng.uniform(1.0, 15.0)))
            out.append(sampler.sample(i, with_marker=i % 3 != 2, height_m=heights[-1]).image)
            bar.update()
    return out, np.array(heights)


def by_height(times: np.ndarray, heights: np.ndarray) -> dict[str, float]:
    """Frames per second in each of ``evaluate``'s height bands."""
    return {
        f"{lo:g}-{hi:g} m": round(float(np.sum(band)) / float(times[band].sum()), 1)
        for lo, hi in BANDS_M
        if (band := (heights >= lo) & (heights < hi)).any()
    }


def time_detector(
    detector: Detector, images: list[np.ndarray], calibration: CameraCalibration
) -> list[float]:
    R = rotation_from_rpy(0.05, -0.03, 0.4)  # noqa: N806
    position = np.array([0.0, 0.0, -10.0])
    detector.sight(images[0])  # warm-up (session and allocations)
    times = []
    with Progress(len(images), detector.name) as bar:
        for image in images:
            t = time.perf_counter()
            detections = detector.sight(image).detections
            if detections:
                try:
                    marker_ned(calibration, detections[0].center_px, position, R, 9.8)
                except GeolocationError:
                    pass
            times.append(time.perf_counter() - t)
            bar.update()
    return times


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--frames", type=int, default=150)
    p.add_argument("--seed", type=int, default=3)
    add_ssd_model_options(p)
    args = p.parse_args(argv)
    cv2.setNumThreads(1)
    calibration = CameraCalibration.load()
    images, heights = frames(max(3, args.frames), args.seed)
    results = {}
    for name, options in (
        ("ssd", {"threads": 1, "lens": calibration.model, **ssd_model_options(args)}),
        ("classical", {"lens": calibration.model}),
    ):
        times = np.array(time_detector(make_detector(name, **options), images, calibration))
        results[name] = {
            "fps": round(len(times) / float(times.sum()), 1),
            "median_ms": round(float(np.median(times)) * 1000, 2),
            "p95_ms": round(float(np.percentile(times, 95)) * 1000, 2),
            "by_height": by_height(times, heights),
        }
    bands = list(results["ssd"]["by_height"])
    print(
        f"{'detector':>10} {'FPS':>7} {'median ms':>10} {'p95 ms':>8} "
        + "".join(f"{'FPS ' + b:>13}" for b in bands)
        + f"   ({len(images)} frames 900x720, one thread)"
    )
    for name, r in results.items():
        print(
            f"{name:>10} {r['fps']:>7.1f} {r['median_ms']:>10.2f} {r['p95_ms']:>8.2f} "
            + "".join(f"{r['by_height'][b]:>13.1f}" for b in bands)
        )
    print(
        json.dumps(
            {
                "ssd_fps": results["ssd"]["fps"],
                "classical_fps": results["classical"]["fps"],
                "ssd_median_ms": results["ssd"]["median_ms"],
                "classical_median_ms": results["classical"]["median_ms"],
                "ssd_fps_by_height": results["ssd"]["by_height"],
                "frames": len(images),
            }
        )
    )


if __name__ == "__main__":
    main()
