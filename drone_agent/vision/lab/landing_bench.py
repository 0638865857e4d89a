"""Closed-loop vision landing bench: lock-step physics + renderer + detector + geolocation + guidance.

    python -m drone_agent.vision.lab.landing_bench --runs 50 --seed 0
    python -m drone_agent.vision.lab.landing_bench --runs 20 --compare      # profiles x filters

Each run: the simulator's multicopter (PX4's position controller, tilt, wind
0–10 m/s with gusts) climbs to 10 m above the roof 0–8 m off the marker; then
every control step the camera renders the true pose through a slightly wrong
"true" lens (the agent keeps the nominal calibration), with varied blur,
brightness and noise and the stream's JPEG compression, on one of six pad
designs (a bare H painted light or dark, whichever contrasts with its roof:
``contrasting_paint``); the detector finds the pad, the lander (EKF-like
position and attitude with GPS drift, the range finder) steers; no MAVLink.
Faster than real time. A frame's detections reach the lander
``--latency-steps`` control steps after it was taken (default one, 50 ms: the
agent's detector works in its own thread and the newest step takes its
result), with the pose it was taken in, as in the agent.

Figures: touchdown error (true centre of mass to true marker, horizontal);
the paper's RMSE (each run's marker estimates L during the descent against the
mean of its estimates between 0 and 0.5 m height, then averaged over runs) as
the paper computes it, on L in the lander's frame (``landing.frame``: its
odometry by default, which GPS wander does not move; ``--set frame=navigation``
keeps the EKF's), which also counts how that frame moved during the descent;
the same with the frame's error taken out (``paper_rmse_nav_free_m``), and on L
carried into the EKF's frame (``paper_rmse_autopilot_frame_m``: what it is in
the autopilot's frame, which a standalone receiver's wander moves); the RMSE of
L against the true marker in the lander's frame of that instant (true marker +
that frame's error: the frame the guidance steers in, so that L − vehicle is
what the guidance flies on); the
per-frame GeoLocation error (each fix against the same reference: the vision
alone); both per band of height; the detection rate (frames with the pad in
view in which it was found); time to land. A run whose marker is never found
(or is lost for good) ends as the agent's would: a position landing on the
estimate near dp_n, or on dp_n, flown to the ground (``runs_gave_up``).
Figure 7 of the paper (per-frame estimate error against height) goes to a
PNG. The last line is JSON.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from drone_agent.sim.sensors import GNSS_RECEIVERS
from drone_agent.sim.world import World
from drone_agent.vision import detectors
from drone_agent.vision.config import DescentProfile, EstimateFilter, LandingConfig
from drone_agent.vision.detectors import DETECTOR_NAMES, Detector, make_detector
from drone_agent.vision.detectors.operating_point import OperatingPoint
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.lab import autopilot_bench
from drone_agent.vision.lab.landing_figures import figure7, height_bands, summarize
from drone_agent.vision.lab.landing_run import RunResult, Scenario, run_one
from drone_agent.vision.lab.progress import Progress

DEFAULT_FIGURE = Path("benchmarks") / "out" / "landing_fig7.png"


def bench(
    args: argparse.Namespace, config: LandingConfig, detector: Detector, label: str
) -> tuple[dict[str, float | int], list[RunResult]]:
    world, calibration = World.load(), CameraCalibration.load()
    results = []
    print(
        f"\n== {label}: profile {config.profile.value}, filter {config.filter.value}, detector {detector.name}"
    )
    print(
        f"{'run':>4} {'offset m':>8} {'wind m/s':>8} {'design':>24} {'landed':>6} {'error m':>8} {'det rate':>8} {'paper rmse':>10} {'true rmse':>9} {'time s':>7}"
    )
    with Progress(args.runs, label) as bar:
        for i in range(args.runs):
            scn = Scenario.draw(args.seed * 100_000 + i)
            r = run_one(
                scn,
                world,
                calibration,
                detector,
                config,
                noise=args.noise,
                latency_steps=args.latency_steps,
            )
            results.append(r)
            state = "yes" if r.landed else ("gave up" if r.gave_up else "no")
            print(
                f"\r{i:>4} {math.hypot(*scn.offset_ne_m):>8.2f} {scn.wind.speed_m_s:>8.1f} {r.design:>24} {state:>6} "
                f"{r.touchdown_error_m:>8.3f} {r.detection_rate:>8.3f} {r.paper_rmse_m:>10.3f} {r.true_rmse_m:>9.3f} {r.time_to_land_s:>7.1f}",
                flush=True,
            )
            bar.update(1, mean_err=float(np.mean([x.touchdown_error_m for x in results])))
    summary = summarize(results)
    for k, v in summary.items():
        print(f"  {k:>24}: {v}")
    print(
        f"  {'height m':>10} {'estimate rmse m':>16} {'fix rmse m':>11} {'steps':>7} {'fixes':>7}"
    )
    for b in height_bands(results):
        est, fix = (
            f"{v:.3f}" if v is not None else "-" for v in (b["estimate_rmse_m"], b["fix_rmse_m"])
        )
        print(
            f"  {b['from_m']:>4.1f}-{b['to_m']:<5.1f} {est:>16} {fix:>11} {b['steps']:>7} {b['fixes']:>7}"
        )
    return summary, results


def _overrides(items: list[str]) -> dict[str, object]:
    """``FIELD=VALUE`` pairs as LandingConfig fields; VALUE is JSON where it parses as JSON."""
    out: dict[str, object] = {}
    for item in items:
        name, sep, raw = item.partition("=")
        if not sep or name not in LandingConfig.model_fields:
            raise ValueError(f"--set {item!r}: expected FIELD=VALUE with FIELD a landing setting")
        try:
            out[name] = json.loads(raw)
        except json.JSONDecodeError:
            out[name] = raw
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--runs", type=int, default=50)
    p.add_argument(
        "--autopilot",
        metavar="URL",
        help="fly the agent's landings on this autopilot over MAVLink instead (PX4 SITL: "
        "udpin://0.0.0.0:14540), the camera rendered from its reported pose "
        "(drone_agent/vision/lab/autopilot_bench.py); --set applies, the in-process options do not",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--detector", choices=DETECTOR_NAMES, default="ssd")
    detectors.add_ssd_model_options(p)
    p.add_argument(
        "--operating-point",
        type=float,
        nargs=3,
        metavar=("THRESHOLD", "ODDS", "PROPOSAL"),
        help="the SSD's score threshold, confirmed odds and confirming proposal score "
        "(`operating_point` chooses them; default: the detector's own)",
    )
    p.add_argument(
        "--profile",
        choices=[v.value for v in DescentProfile],
        default=LandingConfig().profile.value,
    )
    p.add_argument(
        "--filter", choices=[v.value for v in EstimateFilter], default=LandingConfig().filter.value
    )
    p.add_argument(
        "--kp",
        type=float,
        nargs=2,
        metavar=("FORWARD", "RIGHT"),
        default=LandingConfig().kp,
        help="the guidance's proportional gains, 1/s (landing.kp)",
    )
    p.add_argument(
        "--gnss",
        choices=sorted(GNSS_RECEIVERS),
        default="standalone",
        help="the receiver the navigation frame rests on: standalone (0.3 m noise, 0.8 m wander "
        "over minutes) or rtk (2 cm)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="any other landing setting (a LandingConfig field; VALUE as JSON or text), repeatable: "
        "--set filter_process_std_m_s=0.2",
    )
    p.add_argument(
        "--latency-steps",
        type=int,
        default=1,
        help="control steps (50 ms each) from a frame to its detections reaching the lander",
    )
    p.add_argument(
        "--compare",
        action="store_true",
        help="also run every profile x filter on the same scenarios",
    )
    p.add_argument(
        "--figure", type=Path, default=DEFAULT_FIGURE, help="PNG of the paper's Figure 7"
    )
    args = p.parse_args(argv)
    if args.runs < 1:
        p.error("--runs must be at least 1")
    if not 0 <= args.latency_steps <= 20:
        p.error("--latency-steps must be within 0..20")
    if args.operating_point:
        try:
            OperatingPoint(*args.operating_point)
        except ValueError as exc:
            p.error(f"--operating-point: {exc}")
    args.noise = GNSS_RECEIVERS[args.gnss]
    try:
        overrides = _overrides(args.set)
        config = LandingConfig(
            **{
                "profile": DescentProfile(args.profile),
                "filter": EstimateFilter(args.filter),
                "kp": tuple(args.kp),
                **overrides,
            }
        )
    except ValueError as exc:  # pydantic's ValidationError is a ValueError
        p.error(str(exc))
    if args.autopilot:
        summary = autopilot_bench.run(args.autopilot, args.runs, {"landing": config})
        print(json.dumps({**summary, "settings": overrides}))
        return 0
    try:
        options = detectors.ssd_model_options(args) if args.detector == "ssd" else {}
        if args.operating_point and args.detector == "ssd":
            threshold, odds, proposal = args.operating_point
            options |= {
                "score_threshold": threshold,
                "confirmed_odds": odds,
                "confirming_proposal": proposal,
            }
        detector = make_detector(args.detector, lens=CameraCalibration.load().model, **options)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    t0 = time.monotonic()
    summary, results = bench(args, config, detector, "main")
    figure7(
        results,
        args.figure,
        f"Estimate error vs height ({len(results)} runs, {config.profile.value} profile, {config.filter.value} filter)",
    )
    print(f"figure 7: {args.figure}")
    out: dict[str, object] = {
        **summary,
        "profile": config.profile.value,
        "filter": config.filter.value,
        "detector": detector.name,
        **(
            {
                "model": args.model,
                "verifier": args.verifier,
                "operating_point": args.operating_point,
            }
            if args.detector == "ssd"
            else {}
        ),
        "kp": list(config.kp),
        "gnss": args.gnss,
        "latency_steps": args.latency_steps,
        "settings": overrides,
        "height_bands": height_bands(results),
    }
    if args.compare:
        comparison = {}
        for profile in DescentProfile:
            for flt in EstimateFilter:
                if (profile, flt) == (config.profile, config.filter):
                    continue
                variant = config.model_copy(update={"profile": profile, "filter": flt})
                comparison[f"{profile.value}+{flt.value}"], _ = bench(
                    args, variant, detector, f"{profile.value}+{flt.value}"
                )
        comparison[f"{config.profile.value}+{config.filter.value}"] = summary
        print(
            "\nprofile+filter             mean m   p95 m   max m  paper rmse  true rmse  on marker"
        )
        for name, s in comparison.items():
            print(
                f"{name:<24} {s['touchdown_error_mean_m']:>7.3f} {s['touchdown_error_p95_m']:>7.3f} {s['touchdown_error_max_m']:>7.3f} {s['paper_rmse_m']:>11.3f} {s['true_rmse_m']:>10.3f} {s['runs_on_marker']:>6}/{s['runs']}"
            )
        out["comparison"] = comparison
    out["wall_s"] = round(time.monotonic() - t0, 1)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
