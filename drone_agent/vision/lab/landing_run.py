"""One closed-loop landing of the bench: a scenario drawn from a seed, flown to the ground.

The simulator's multicopter, sensors, wind and camera around the agent's own
:class:`PrecisionLander`, in lock step and without MAVLink; a run whose marker is
never found (or is lost for good) ends in the agent's position landing, flown to the
ground. The figures of one run are a :class:`RunResult`; ``landing_bench`` runs many.
"""

from __future__ import annotations

import dataclasses
import math
import random
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from drone_agent.config import FlightSettings
from drone_agent.sim.airframe import AirframeConfig, ControlLimits
from drone_agent.sim.camera import CameraEffects, CameraRenderer, Scene, perturbed_calibration
from drone_agent.sim.camera.designs import MarkerDesign, mean_luminance
from drone_agent.sim.physics import Multicopter, Setpoint
from drone_agent.sim.rotation import quat_to_mat
from drone_agent.sim.sensors import Estimator, Gps, NoiseConfig, RangeFinder
from drone_agent.sim.wind import WindConfig, WindModel
from drone_agent.sim.world import World
from drone_agent.vision.config import LandingConfig
from drone_agent.vision.detectors import Detector, Sighting
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.landing import PrecisionLander, VehicleSample
from drone_agent.vision.landing_stages import LanderStage

DESIGNS = (
    "h_square",
    "h_circle",
    "h_square_inverse_border",
    "h_polygon_border",
    "h_circle_inverse",
    "h_bare_border",
)
PX4_LAND_SPEED_M_S = 0.7  # MPC_LAND_SPEED: Land mode's descent near the ground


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
        if state.on_ground and lander.stage in (LanderStage.TOUCHDOWN, LanderStage.DESCENDING):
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
    with_fix = np.array([e[1] is not None for e in log], bool)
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
        fix_true_rmse_m=_rmse(fix_errors[descent[with_fix]]),
        heights=heights[with_fix].tolist(),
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
