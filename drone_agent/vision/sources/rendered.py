"""A camera rendered from the autopilot's *reported* pose and a world file.

PX4 SITL's SIH simulator has no camera. This source asks the agent for the
pose the autopilot reports (position and attitude from telemetry), renders
what the downward fisheye would see in the world file with the simulator's
renderer, and serves it like any camera, so the whole vision landing runs
against PX4 SITL. The pose lags the truth by the telemetry latency and carries
the EKF's error, so the landing sees (and must tolerate) what a real camera
on that vehicle would: a view consistent with where the vehicle thinks it is.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from drone_agent.sim.camera import CameraEffects, CameraRenderer
from drone_agent.sim.world import World
from drone_agent.vision.fisheye import CameraCalibration, rotation_from_rpy
from drone_agent.vision.sources.base import FrameSource
from skydrop_contracts.geo import GeoPoint


@dataclass(frozen=True, slots=True)
class ReportedPose:
    position: GeoPoint  # the vehicle's centre of mass (AMSL altitude)
    attitude_rpy_rad: tuple[float, float, float]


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
    ) -> None:
        super().__init__("render")
        if not 0.5 <= fps <= 60:
            raise ValueError("fps must be within 0.5..60")
        self.world = world
        self.pose = pose
        self.period_s = 1.0 / fps
        self.renderer = CameraRenderer(calibration, world, effects=effects, seed=seed)

    def render(self, pose: ReportedPose, t_s: float) -> np.ndarray:
        ned = self.world.projection.to_ned(pose.position)
        position = np.array([ned.north_m, ned.east_m, ned.down_m])
        return self.renderer.render(position, rotation_from_rpy(*pose.attitude_rpy_rad), t_s)

    async def _run(self) -> None:
        t0 = next_t = time.monotonic()
        while True:
            pose = self.pose()
            taken = time.monotonic()  # the pose's moment, not the end of a slow render
            if pose is not None:
                self._publish(await asyncio.to_thread(self.render, pose, taken - t0), taken)
            next_t = max(next_t + self.period_s, time.monotonic())
            await asyncio.sleep(max(0.0, next_t - time.monotonic()))
