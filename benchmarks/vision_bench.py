"""Vision speed: detect + geolocate on 900 x 720 frames, one core, SSD and classical.

Frames are rendered (held-out split) at heights over 1–15 m, a third of
them without a pad, with blur, brightness and noise; they are rendered
first, so only detection as the agent runs it (``Detector.sight``: resize,
onnxruntime on one thread, NMS, the verifier, centre refinement, and the
candidates of a frame without a detection) and the geolocation of the best
detection are timed, overall and per band of height: close up (1–3 m, the
landing's last metres) the pad's box is largest and its crops cost the most.
OpenCV is limited to one thread too. The peer measured in the same run is OpenCV's
ArUco detection on the same frames (``cv2.aruco.ArucoDetector``, DICT_4X4_50,
default parameters): the detectors take turns frame by frame, so a machine that
slows down under other load slows all of them alike, and the ratio
``ssd_over_aruco`` holds where the absolute rate moves. Targets: the SSD at ≥ 30 FPS
(the camera's rate, so no frame is dropped) in every height band, and ≥ 0.6× ArUco.

    .venv/bin/python -m benchmarks.vision_bench [--frames 150] [--model M] [--verifier V]

Prints the CPU and a table and ends with one JSON line (``ssd_fps``, ``classical_fps``,
``aruco_fps``, ``ssd_over_aruco``, and ``ssd_fps_by_height``: the SSD's rate in each band,
whose least must reach the target too).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from typing import TypedDict

import cv2
import numpy as np

from drone_agent.vision.detectors import (
    Detector,
    add_ssd_model_options,
    make_detector,
    ssd_model_options,
)
from drone_agent.vision.fisheye import CameraCalibration, rotation_from_rpy
from drone_agent.vision.geolocate import GeolocationError, marker_ned
from drone_agent.vision.lab.dataset import SceneSampler
from drone_agent.vision.lab.evaluate import BANDS_M
from drone_agent.vision.lab.progress import Progress, cpu_name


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


class _Timing(TypedDict):
    fps: float
    median_ms: float
    p95_ms: float
    by_height: dict[str, float]


def by_height(times: np.ndarray, heights: np.ndarray) -> dict[str, float]:
    """Frames per second in each of ``evaluate``'s height bands."""
    return {
        f"{lo:g}-{hi:g} m": round(float(np.sum(band)) / float(times[band].sum()), 1)
        for lo, hi in BANDS_M
        if (band := (heights >= lo) & (heights < hi)).any()
    }


def geolocated(detector: Detector, calibration: CameraCalibration) -> Callable[[np.ndarray], None]:
    """Detection as the agent runs it, and the geolocation of the best detection."""
    R = rotation_from_rpy(0.05, -0.03, 0.4)  # noqa: N806
    position = np.array([0.0, 0.0, -10.0])

    def run(image: np.ndarray) -> None:
        detections = detector.sight(image).detections
        if detections:
            try:
                marker_ned(calibration, detections[0].center_px, position, R, 9.8)
            except GeolocationError:
                pass

    return run


def aruco() -> Callable[[np.ndarray], None]:
    """OpenCV's ArUco marker detection, default parameters, DICT_4X4_50."""
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
    detector = cv2.aruco.ArucoDetector(dictionary, cv2.aruco.DetectorParameters())
    return lambda image: detector.detectMarkers(image) and None


def time_in_turns(
    runs: dict[str, Callable[[np.ndarray], None]], images: list[np.ndarray]
) -> dict[str, np.ndarray]:
    """Seconds per frame of each, the runs taking turns on every frame."""
    for run in runs.values():
        run(images[0])  # warm-up (sessions and allocations)
    times: dict[str, list[float]] = {name: [] for name in runs}
    with Progress(len(images), "+".join(runs)) as bar:
        for image in images:
            for name, run in runs.items():
                t = time.perf_counter()
                run(image)
                times[name].append(time.perf_counter() - t)
            bar.update()
    return {name: np.array(t) for name, t in times.items()}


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
    runs = {
        "ssd": geolocated(
            make_detector("ssd", threads=1, lens=calibration.model, **ssd_model_options(args)),
            calibration,
        ),
        "classical": geolocated(make_detector("classical", lens=calibration.model), calibration),
        "aruco": aruco(),
    }
    results: dict[str, _Timing] = {}
    for name, times in time_in_turns(runs, images).items():
        results[name] = {
            "fps": round(len(times) / float(times.sum()), 1),
            "median_ms": round(float(np.median(times)) * 1000, 2),
            "p95_ms": round(float(np.percentile(times, 95)) * 1000, 2),
            "by_height": by_height(times, heights),
        }
    bands = list(results["ssd"]["by_height"])
    ratio = {
        b: round(results["ssd"]["by_height"][b] / results["aruco"]["by_height"][b], 3)
        for b in bands
    }
    print(f"CPU: {cpu_name()}")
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
        f"{'ssd/aruco':>10} {results['ssd']['fps'] / results['aruco']['fps']:>7.3f} {'':>10} {'':>8} "
        + "".join(f"{ratio[b]:>13.3f}" for b in bands)
    )
    print(
        json.dumps(
            {
                "ssd_fps": results["ssd"]["fps"],
                "classical_fps": results["classical"]["fps"],
                "aruco_fps": results["aruco"]["fps"],
                "ssd_over_aruco": round(results["ssd"]["fps"] / results["aruco"]["fps"], 3),
                "ssd_over_aruco_by_height": ratio,
                "ssd_median_ms": results["ssd"]["median_ms"],
                "classical_median_ms": results["classical"]["median_ms"],
                "ssd_fps_by_height": results["ssd"]["by_height"],
                "frames": len(images),
                "cpu": cpu_name(),
            }
        )
    )


if __name__ == "__main__":
    main()
