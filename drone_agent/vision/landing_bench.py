"""Closed-loop vision landing bench: lock-step physics + renderer + detector + geolocation + guidance.

    python -m drone_agent.vision.landing_bench --runs 50 --seed 0
    python -m drone_agent.vision.landing_bench --runs 20 --compare      # profiles x filters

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
import dataclasses
import json
import math
import random
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drone_agent.config import FlightSettings
from drone_agent.sim.camera import CameraEffects, CameraRenderer, Scene, perturbed_calibration
from drone_agent.sim.camera.designs import MarkerDesign, mean_luminance
from drone_agent.sim.physics import AirframeConfig, ControlLimits, Multicopter, Setpoint
from drone_agent.sim.rotation import quat_to_mat
from drone_agent.sim.sensors import GNSS_RECEIVERS, Estimator, Gps, NoiseConfig, RangeFinder
from drone_agent.sim.wind import WindConfig, WindModel
from drone_agent.sim.world import World
from drone_agent.vision import autopilot_bench, detectors
from drone_agent.vision.config import DescentProfile, EstimateFilter, LandingConfig
from drone_agent.vision.detectors import DETECTOR_NAMES, Detector, Sighting, make_detector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.landing import LandingPhase, PrecisionLander, VehicleSample
from drone_agent.vision.progress import Progress

DESIGNS = (
    "h_square",
    "h_circle",
    "h_square_inverse_border",
    "h_polygon_border",
    "h_circle_inverse",
    "h_bare_border",
)
PX4_LAND_SPEED_M_S = 0.7  # MPC_LAND_SPEED: Land mode's descent near the ground
DEFAULT_FIGURE = Path("benchmarks") / "out" / "landing_fig7.png"


@dataclass(frozen=True)
class Scenario:
    seed: int
    offset_ne_m: tuple[float, float]
    yaw_rad: float
    wind: WindConfig
    effects: CameraEffects
    design: str

    @classmethod
    def draw(cls, seed: int) -> Scenario:
        rng = np.random.default_rng([seed, 77])
        r, a = 8.0 * math.sqrt(float(rng.random())), float(rng.uniform(0, 2 * math.pi))
        return cls(
            seed=seed,
            offset_ne_m=(r * math.cos(a), r * math.sin(a)),
            yaw_rad=float(rng.uniform(-math.pi, math.pi)),
            wind=WindConfig(
                speed_m_s=float(rng.uniform(0, 10)),
                from_direction_deg=float(rng.uniform(0, 360)),
                gust_std_m_s=float(rng.uniform(0, 2)),
            ),
            effects=CameraEffects(
                motion_blur_px=float(rng.uniform(0, 3)),
                brightness=float(rng.uniform(0.6, 1.4)),
                brightness_variation=0.2,
                noise_std=float(rng.uniform(1, 5)),
                jpeg_quality=85,  # what the MJPEG stream does to every frame
            ),
            design=str(rng.choice(DESIGNS)),
        )


@dataclass
class RunResult:
    scenario: Scenario
    design: str  # the pad's design as painted (contrasting_paint)
    landed: bool
    gave_up: bool
    touchdown_error_m: float
    on_marker: bool
    time_to_land_s: float
    detection_rate: float
    paper_rmse_m: float
    paper_rmse_nav_free_m: float
    paper_rmse_autopilot_frame_m: float
    true_rmse_m: float
    fix_true_rmse_m: float
    heights: list[float] = field(default_factory=list)  # of the frames the pad was found in
    fix_errors: list[float] = field(default_factory=list)
    estimate_heights: list[float] = field(default_factory=list)  # every step of the descent
    estimate_errors: list[float] = field(default_factory=list)  # L against the true marker


def contrasting_paint(design: str, scene: Scene, world: World) -> str:
    """The design as an operator paints it on this roof: a bare H that would blend into the
    surface under it (:meth:`MarkerDesign.blends_into`) takes the other polarity. Seed 3's runs
    27, 31 and 49 (a light H on a membrane roof) landed by position before.
    """
    m = world.markers[0]
    surface = scene.ground_levels[-1]
    for b, roof in zip(world.buildings, scene.buildings, strict=True):
        if b.contains(m.north_m, m.east_m):
            surface = roof.roof_levels[-1]
    if not MarkerDesign.named(design).blends_into(mean_luminance(surface)):
        return design
    parts = design.split("_")
    flipped = (
        [p for p in parts if p != "inverse"]
        if "inverse" in parts
        else [*parts[:2], "inverse", *parts[2:]]
    )
    return "_".join(flipped)


def _rmse(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(values**2, axis=1)))) if len(values) else float("nan")


def run_one(
    scn: Scenario,
    world: World,
    calibration: CameraCalibration,
    detector: Detector,
    config: LandingConfig,
    start_height_m: float = 10.0,
    dt: float = 0.05,
    max_s: float = 240.0,
    noise: NoiseConfig | None = None,
    latency_steps: int = 1,
) -> RunResult:
    m = world.marker("destination")
    world = dataclasses.replace(world, markers=(dataclasses.replace(m, design=scn.design),))
    scene = Scene.from_world(world, scn.seed)
    design = contrasting_paint(scn.design, scene, world)
    if design != scn.design:
        world = dataclasses.replace(world, markers=(dataclasses.replace(m, design=design),))
        scene = Scene.from_world(world, scn.seed)
    m = world.markers[0]
    marker = np.array([m.north_m, m.east_m, world.ground_alt_amsl - m.alt_amsl])
    true_cal = perturbed_calibration(calibration, np.random.default_rng([scn.seed, 1]))
    renderer = CameraRenderer(true_cal, scene, effects=scn.effects, seed=scn.seed)
    rng = random.Random(scn.seed)
    noise = noise or NoiseConfig()
    gps, lidar = Gps(noise, world, rng), RangeFinder(noise, world, rng)
    estimator = Estimator(noise, gps, rng)
    start = marker[:2] + np.array(scn.offset_ne_m)
    mc = Multicopter(
        AirframeConfig(),
        ControlLimits(),
        world,
        wind=WindModel(scn.wind, random.Random(scn.seed + 1)),
        start_north_m=float(start[0]),
        start_east_m=float(start[1]),
        start_yaw_rad=scn.yaw_rad,
    )
    mc.armed = True
    hover = (float(start[0]), float(start[1]), float(marker[2] - start_height_m))
    mc.setpoint = Setpoint.position(*hover, yaw_rad=scn.yaw_rad)
    t = 0.0
    while t < 60.0:  # climb and settle (the approach phase's hover), no camera needed
        state = mc.step(dt)
        gps.read(state, dt)
        t += dt
        if (
            abs(state.position_ned_m[2] - hover[2]) < 0.1
            and math.hypot(*state.velocity_ned_m_s) < 0.2
            and t > 5.0
        ):
            break
    # The agent only knows dp_n (the marker's surveyed point): its guess, in the navigation frame.
    lander_guess = marker + np.array(gps.drift_ned_m)
    lander = PrecisionLander(config, calibration, lander_guess)
    t0 = t
    in_view = found = 0
    # per frame not yet detected: the pose it was taken in (the autopilot's), its detections, the
    # pad in view, the true position then
    frames: deque[tuple[VehicleSample, Sighting, bool, np.ndarray]] = deque()
    # height, this step's fix, the estimate L, the navigation error now and at the fix's frame
    # (the lander's frame - truth: the frame its estimates are in), L in the autopilot's frame
    log: list[tuple[float, np.ndarray | None, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    landed = gave_up = False
    while t - t0 < max_s:
        state = mc.state
        gps.read(state, dt)
        est = estimator.update(state, dt)
        reading = lidar.read(state)
        R_true = np.array(quat_to_mat(state.quaternion))  # noqa: N806
        sample = VehicleSample(
            t,
            np.array(est.position_ned_m),
            np.array(est.velocity_ned_m_s),
            np.array(quat_to_mat(est.quaternion)),
            reading.distance_m if reading.valid else None,
        )
        frame = renderer.render(np.array(state.position_ned_m), R_true, t)
        visible = renderer.project_marker(
            "destination", np.array(state.position_ned_m), R_true
        ).visible
        truth = np.array(state.position_ned_m)
        frames.append((sample, detector.sight(frame), visible, truth))
        if len(frames) > latency_steps:
            seen, sighting, visible, seen_truth = frames.popleft()
            step = lander.update(
                sample,
                sighting.detections,
                seen=None if seen is sample else seen,
                candidates=sighting.candidates,
            )
        else:
            step = lander.update(sample, [])
            seen, visible, seen_truth = sample, False, truth
        nav_error = (lander.frame.to_landing(t, sample.position_ned_m) - truth)[:2]
        seen_nav_error = (lander.frame.to_landing(seen.t_s, seen.position_ned_m) - seen_truth)[:2]
        if visible:  # the pad was in the frame this step's detections come from
            in_view += 1
            found += step.detected
        if step.estimate_ned_m is not None and step.height_m is not None:
            fix = step.fix_ned_m[:2] if step.fix_ned_m is not None else None
            in_autopilot = lander.frame.to_navigation(step.estimate_ned_m)[:2]
            log.append(
                (
                    step.height_m,
                    fix,
                    step.estimate_ned_m[:2],
                    nav_error,
                    seen_nav_error,
                    in_autopilot,
                )
            )
        if step.give_up:
            gave_up = True
            target = _position_landing_target(
                None
                if step.estimate_ned_m is None
                else lander.frame.to_navigation(step.estimate_ned_m),
                lander_guess,
            )
            t, landed = _position_landing(mc, gps, estimator, target, t, t0 + max_s, dt)
            break
        vn, ve, vd = (float(v) for v in step.velocity_ned_m_s)
        mc.setpoint = Setpoint.velocity(vn, ve, vd, yaw_rad=step.yaw_rad)
        state = mc.step(dt)
        t += dt
        if state.on_ground and lander.phase in (LandingPhase.TOUCHDOWN, LandingPhase.DESCENDING):
            landed = True
            break
    pos = np.array(mc.state.position_ned_m)
    err = pos[:2] - marker[:2]
    c, s = math.cos(m.heading_rad), math.sin(m.heading_rad)
    along, across = err[0] * c + err[1] * s, -err[0] * s + err[1] * c
    on_marker = landed and abs(along) <= m.size_m / 2 and abs(across) <= m.size_m / 2
    # L (Algorithm 1: held when unseen) at every step; per-frame fixes where the pad was found.
    heights = np.array([e[0] for e in log])
    es = np.array([e[2] for e in log]).reshape(-1, 2)
    nav = np.array([e[3] for e in log]).reshape(-1, 2)
    es_autopilot = np.array([e[5] for e in log]).reshape(-1, 2)
    seen = np.array([e[1] is not None for e in log], bool)
    fx = np.array([e[1] for e in log if e[1] is not None]).reshape(-1, 2)
    fx_nav = np.array([e[4] for e in log if e[1] is not None]).reshape(-1, 2)
    descent = heights <= start_height_m + 0.5
    near = heights <= 0.5

    def paper(values: np.ndarray) -> float:
        """RMSE of the descent's estimates about the mean of those between 0 and 0.5 m height."""
        return _rmse(values[descent] - values[near].mean(axis=0)) if near.any() else float("nan")

    # Fixes and the estimate against the marker where the navigation frame put it at their instant
    # (an EKF position off by d puts everything it sees off by d too): the vision and the filter.
    fix_errors = fx - (marker[:2] + fx_nav)
    estimate_errors = (es - marker[:2] - nav)[descent]
    return RunResult(
        scenario=scn,
        design=design,
        landed=landed,
        gave_up=gave_up,
        touchdown_error_m=float(np.hypot(*err)),
        on_marker=bool(on_marker),
        time_to_land_s=t - t0,
        detection_rate=found / in_view if in_view else 0.0,
        paper_rmse_m=paper(es),
        paper_rmse_nav_free_m=paper(es - nav),
        paper_rmse_autopilot_frame_m=paper(es_autopilot),
        true_rmse_m=_rmse(estimate_errors),
        fix_true_rmse_m=_rmse(fix_errors[descent[seen]]),
        heights=heights[seen].tolist(),
        fix_errors=np.hypot(*fix_errors.T).tolist() if len(fx) else [],
        estimate_heights=heights[descent].tolist(),
        estimate_errors=np.hypot(*estimate_errors.T).tolist() if len(estimate_errors) else [],
    )


def _position_landing_target(estimate: np.ndarray | None, dp_n: np.ndarray) -> np.ndarray:
    """Where the agent's position landing goes (PositionLandingPhase): the estimate near dp_n, else dp_n."""
    radius = FlightSettings().position_land_estimate_radius_m
    if estimate is not None and math.hypot(*(estimate[:2] - dp_n[:2])) <= radius:
        return estimate[:2]
    return dp_n[:2]


def _position_landing(
    mc: Multicopter,
    gps: Gps,
    estimator: Estimator,
    target_ne: np.ndarray,
    t: float,
    until_s: float,
    dt: float,
) -> tuple[float, bool]:
    """The fallback flown to the ground: settle over the target, then PX4's Land at MPC_LAND_SPEED.

    PX4 flies its EKF frame, so the target (in that frame) is chased through the navigation error
    of each step. Returns the time and whether the vehicle touched down.
    """
    settle = FlightSettings().settle_speed_m_s
    hold_down_m = mc.state.position_ned_m[2]
    descending = False
    while t < until_s:
        state = mc.state
        gps.read(state, dt)
        est = estimator.update(state, dt)
        nav = np.array(est.position_ned_m[:2]) - np.array(state.position_ned_m[:2])
        n, e = (float(v) for v in target_ne - nav)
        if not descending:
            off = math.hypot(n - state.position_ned_m[0], e - state.position_ned_m[1])
            descending = off < 0.5 and math.hypot(*state.velocity_ned_m_s[:2]) < settle
        mc.setpoint = Setpoint(
            position_ned_m=(n, e, math.nan if descending else hold_down_m),
            velocity_ned_m_s=(math.nan, math.nan, PX4_LAND_SPEED_M_S if descending else math.nan),
        )
        state = mc.step(dt)
        t += dt
        if state.on_ground:
            return t, True
    return t, False


def summarize(results: list[RunResult]) -> dict[str, float | int]:
    errs = np.array([r.touchdown_error_m for r in results])

    def mean(key: str) -> float:
        vals = [getattr(r, key) for r in results if math.isfinite(getattr(r, key))]
        return round(float(np.mean(vals)), 4) if vals else float("nan")

    return {
        "runs": len(results),
        "runs_on_marker": sum(r.on_marker for r in results),
        "runs_gave_up": sum(r.gave_up for r in results),
        "touchdown_error_mean_m": round(float(errs.mean()), 4),
        "touchdown_error_p95_m": round(float(np.percentile(errs, 95)), 4),
        "touchdown_error_max_m": round(float(errs.max()), 4),
        "paper_rmse_m": mean("paper_rmse_m"),
        "paper_rmse_nav_free_m": mean("paper_rmse_nav_free_m"),
        "paper_rmse_autopilot_frame_m": mean("paper_rmse_autopilot_frame_m"),
        "true_rmse_m": mean("true_rmse_m"),
        "per_frame_true_rmse_m": mean("fix_true_rmse_m"),
        "detection_rate": mean("detection_rate"),
        "time_to_land_mean_s": mean("time_to_land_s"),
    }


HEIGHT_BANDS_M = ((0.0, 0.5), (0.5, 1.0), (1.0, 3.0), (3.0, 6.0), (6.0, 11.0))


def height_bands(results: list[RunResult]) -> list[dict[str, float | int | None]]:
    """RMSE of the estimate L and of the per-frame fixes per band of height, over all runs' steps.

    A band with no step (or no fix: below the blind height) has ``None`` for its RMSE.
    """

    def band_rmse(h: list[float], e: list[float], lo: float, hi: float) -> tuple[float | None, int]:
        x = np.asarray(e)[(np.asarray(h) >= lo) & (np.asarray(h) < hi)] if h else np.zeros(0)
        return (round(float(np.sqrt(np.mean(x**2))), 4) if len(x) else None), len(x)

    estimates = (
        [v for r in results for v in r.estimate_heights],
        [v for r in results for v in r.estimate_errors],
    )
    fixes = ([v for r in results for v in r.heights], [v for r in results for v in r.fix_errors])
    out: list[dict[str, float | int | None]] = []
    for lo, hi in HEIGHT_BANDS_M:
        est, n = band_rmse(*estimates, lo, hi)
        fix, n_fix = band_rmse(*fixes, lo, hi)
        out.append(
            {
                "from_m": lo,
                "to_m": hi,
                "estimate_rmse_m": est,
                "fix_rmse_m": fix,
                "steps": n,
                "fixes": n_fix,
            }
        )
    return out


def figure7(results: list[RunResult], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for r in results:
        ax.plot(r.heights, r.fix_errors, lw=0.6, alpha=0.5)
    ax.set_xlabel("lens height above the pad (m)")
    ax.set_ylabel("per-frame marker estimate error (m)")
    ax.set_title(title)
    ax.invert_xaxis()
    ax.grid(alpha=0.3)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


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
        "(drone_agent/vision/autopilot_bench.py); --set applies, the in-process options do not",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--detector", choices=DETECTOR_NAMES, default="ssd")
    detectors.add_ssd_model_options(p)
    p.add_argument(
        "--operating-point",
        type=float,
        nargs=2,
        metavar=("FACTOR", "THRESHOLD"),
        help="the SSD's outline penalty and score threshold (`operating_point` chooses them; "
        "default: the detector's own)",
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
    if args.operating_point and not (
        0.0 < args.operating_point[0] <= 1.0 and 0.0 < args.operating_point[1] < 1.0
    ):
        p.error("--operating-point: the factor must be within (0, 1] and the threshold (0, 1)")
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
            options["no_h_shape_factor"], options["score_threshold"] = args.operating_point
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
