"""``render://``: a camera rendered from the autopilot's *reported* pose and a world file.

PX4 SITL's SIH simulator has no camera. This source asks the agent for the
pose the autopilot reports (position and attitude from telemetry), renders
what the downward fisheye would see in the world file with the simulator's
renderer, and serves it like any camera, so the whole vision landing runs
against PX4 SITL. The pose lags the truth by the telemetry latency and carries
the EKF's horizontal error, so the landing sees (and must tolerate) what a
real camera on that vehicle would: a view consistent with where the vehicle
thinks it is.

Its height is the range finder's when there is a reading: a real camera's view
scales with the true height, which the range finder measures, not with the
estimate's altitude, which drifts (PX4 SIH's by about 2 m over 40 minutes on
the ground). Rendered at the estimate's altitude, a drifted estimate showed the
pad from metres too high while the range finder read the truth, and the
landing's fixes near the ground came out decimetres off. The reading is taken
from where the agent has its range finder (``rangefinder_position_body_m``, the
landing setting): read from the centre of mass instead, the view was 0.22 m
nearer the pad than the lander thought, and with the lens 0.25 m ahead of the
centre of mass every fix over the pad came out behind it, 5 cm at 1 m.

It lives with the simulator, not with the flight vision: the agent's ``open_camera``
(``drone_agent/main.py``) imports it only for a ``render://`` URI, so a vehicle's vision
never depends on the simulator.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from dataclasses import dataclass
from urllib.parse import parse_qs, urlparse

import numpy as np

from drone_agent.sim.camera import CameraEffects, CameraRenderer
from drone_agent.sim.world import World
from drone_agent.vision.fisheye import (
    DEFAULT_CALIBRATION_PATH,
    CameraCalibration,
    rotation_from_rpy,
)
from drone_agent.vision.sources.base import FrameSource
from skydrop_contracts.geo import GeoPoint

#: A longer reading is not taken for the height (beyond the simulator's and SIH's lidars).
MAX_RANGE_M = 40.0


@dataclass(frozen=True, slots=True)
class ReportedPose:
    position: GeoPoint  # the vehicle's centre of mass (AMSL altitude)
    attitude_rpy_rad: tuple[float, float, float]
    range_m: float | None = None  # the range finder, along the body's down axis


PoseProvider = Callable[[], ReportedPose | None]


class RenderedSource(FrameSource):
    def __init__(
        self,
        world: World,
        calibration: CameraCalibration,
        pose: PoseProvider,
        fps: float = 30.0,
        effects: CameraEffects | None = None,
        seed: int = 0,
        rangefinder_position_body_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        super().__init__("render")
        if not 0.5 <= fps <= 60:
            raise ValueError("fps must be within 0.5..60")
        self.world = world
        self.pose = pose
        self.period_s = 1.0 / fps
        self.rangefinder_body_m = np.array(rangefinder_position_body_m, np.float64)
        self.renderer = CameraRenderer(calibration, world, effects=effects, seed=seed)

    def render(self, pose: ReportedPose, t_s: float) -> np.ndarray:
        ned = self.world.projection.to_ned(pose.position)
        rotation = rotation_from_rpy(*pose.attitude_rpy_rad)
        down = ned.down_m
        if pose.range_m is not None and 0.0 < pose.range_m <= MAX_RANGE_M:
            surface = self.world.surface_alt_amsl(ned.north_m, ned.east_m)
            # The centre of mass's height: the tilted beam's, plus where the beam starts.
            height = pose.range_m * float(rotation[2, 2]) + float(
                (rotation @ self.rangefinder_body_m)[2]
            )
            down = self.world.projection.ref_alt_amsl_m - surface - height
        position = np.array([ned.north_m, ned.east_m, down])
        return self.renderer.render(position, rotation, t_s)

    async def _run(self) -> None:
        t0 = next_t = time.monotonic()
        while True:
            pose = self.pose()
            taken = time.monotonic()  # the pose's moment, not the end of a slow render
            if pose is not None:
                self._publish(await asyncio.to_thread(self.render, pose, taken - t0), taken)
            next_t = max(next_t + self.period_s, time.monotonic())
            await asyncio.sleep(max(0.0, next_t - time.monotonic()))


def open_rendered(
    uri: str,
    pose: PoseProvider | None,
    rangefinder_position_body_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> RenderedSource:
    """The source ``render:///path/world.toml?calibration=PATH&fps=30`` names (not started)."""
    if pose is None:
        raise ValueError("a render:// camera needs the autopilot's reported pose (pose=...)")
    parsed = urlparse(uri.strip())
    query = parse_qs(parsed.query)
    calibration = CameraCalibration.load(
        query.get("calibration", [str(DEFAULT_CALIBRATION_PATH)])[0]
    )
    fps = float(query.get("fps", ["30"])[0])
    return RenderedSource(
        World.load(parsed.path),
        calibration,
        pose,
        fps=fps,
        rangefinder_position_body_m=rangefinder_position_body_m,
    )
