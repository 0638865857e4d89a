"""Runs simulated vehicles in real time (or faster), with their MAVLink links, camera and truth.

``SimProcess`` is one vehicle as ``skydrop-sim`` runs it: the ``SimVehicle``,
its ``MavlinkEndpoint`` (GCS and API links), the camera (renderer from the true
pose + MJPEG/frame HTTP server, ``drone_agent.sim.camera``) and the truth
endpoint. ``run_realtime`` steps any number of them on one event loop:
simulated time advances ``speed_factor`` times faster than the wall clock, in
steps of ``step_s``; MAVLink rates and timestamps follow simulated time as PX4
SITL's lock-step does. When the machine cannot keep up the loop falls behind
gracefully (``RealtimeStats.realtime_factor`` says by how much).
"""

from __future__ import annotations

import asyncio
import math
import time
from dataclasses import dataclass

import numpy as np
import structlog

from drone_agent.sim.camera import CameraRenderer, perturbed_calibration
from drone_agent.sim.camera.stream import MjpegServer
from drone_agent.sim.config import SimSettings
from drone_agent.sim.mavlink.endpoint import MavlinkEndpoint
from drone_agent.sim.mavlink.link import LinkConfig
from drone_agent.sim.truth import TruthLog, TruthServer
from drone_agent.sim.vehicle import SimVehicle
from drone_agent.sim.world import World
from drone_agent.vision.fisheye import CameraCalibration

log = structlog.get_logger(__name__)
_MIN_WALL_TICK_S = 0.004


def link_configs(settings: SimSettings) -> list[LinkConfig]:
    ports = settings.link.ports
    links = [LinkConfig("api", ports["api_local"], ports["api_remote"], "onboard")]
    if settings.link.gcs_link:
        links.append(LinkConfig("gcs", ports["gcs_local"], ports["gcs_remote"], "normal"))
    return links


class SimProcess:
    def __init__(self, settings: SimSettings, world: World | None = None) -> None:
        self.settings = settings
        self.world = world or World.load(settings.world_path)
        north, east = 0.0, 0.0
        if settings.home_lat is not None and settings.home_lon is not None:
            north, east = self.world.projection.project(settings.home_lat, settings.home_lon)
        self.vehicle = SimVehicle(
            self.world, settings.vehicle_setup(north, east), seed=settings.seed
        )
        self.endpoint = MavlinkEndpoint(self.vehicle, link_configs(settings))
        self.truth_server = (
            TruthServer(self.vehicle.truth, port=settings.truth_port)
            if settings.truth_port is not None
            else None
        )
        self.truth_log = TruthLog(settings.truth_log) if settings.truth_log else None
        self.camera: MjpegServer | None = None
        self._renderer: CameraRenderer | None = None
        self._pose = self._current_pose()

    def _current_pose(self) -> tuple[np.ndarray, np.ndarray, float]:
        s = self.vehicle.mc.state
        return np.array(s.position_ned_m), s.rotation_ned_body(), s.time_s

    def _render(self) -> np.ndarray | None:
        assert self._renderer is not None
        position, rotation, t = self._pose  # one snapshot: never a half-stepped pose
        return self._renderer.render(position, rotation, t)

    async def start(self) -> None:
        await self.endpoint.open()
        if self.truth_server is not None:
            await self.truth_server.start()
        cam = self.settings.camera
        if cam.enabled:
            calibration = CameraCalibration.load(cam.calibration)
            if cam.calibration_error:
                calibration = perturbed_calibration(
                    calibration, np.random.default_rng(self.settings.seed)
                )
            self._renderer = CameraRenderer(
                calibration, self.world, effects=cam.effects, seed=self.settings.seed
            )
            self.camera = MjpegServer(
                self._render, port=cam.http_port, fps=cam.fps, jpeg_quality=cam.jpeg_quality
            )
            await self.camera.start()
        log.info("sim vehicle ready", **self.describe())

    def describe(self) -> dict[str, object]:
        ports = {f"{link.config.name}_local_port": link.local_port for link in self.endpoint.links}
        ports.update(
            {
                f"{link.config.name}_remote_port": link.config.remote_port
                for link in self.endpoint.links
            }
        )
        return {
            "system_id": self.endpoint.system_id,
            **ports,
            "truth_port": self.truth_server.port if self.truth_server else None,
            "camera_port": self.camera.port if self.camera else None,
            "speed_factor": self.settings.speed_factor,
        }

    def step(self, dt: float) -> None:
        self.vehicle.step(dt)
        self._pose = self._current_pose()
        self.endpoint.tick()
        if self.truth_log is not None:
            self.truth_log.maybe_write(self.vehicle.time_s, self.vehicle.truth)

    async def close(self) -> None:
        self.endpoint.close()
        if self.camera is not None:
            await self.camera.close()
        if self.truth_server is not None:
            await self.truth_server.close()
        if self.truth_log is not None:
            self.truth_log.close()


@dataclass
class RealtimeStats:
    sim_s: float = 0.0
    wall_s: float = 0.0
    late_ticks: int = 0

    @property
    def realtime_factor(self) -> float:
        return self.sim_s / self.wall_s if self.wall_s > 0 else 0.0


async def run_realtime(
    processes: list[SimProcess],
    speed_factor: float,
    step_s: float,
    stop: asyncio.Event,
    max_sim_s: float | None = None,
) -> RealtimeStats:
    """Step every process until ``stop`` is set (or ``max_sim_s`` of simulated time)."""
    steps_per_tick = max(1, math.ceil(_MIN_WALL_TICK_S * speed_factor / step_s))
    wall_tick = steps_per_tick * step_s / speed_factor
    stats = RealtimeStats()
    start = time.perf_counter()
    next_tick = start
    while not stop.is_set() and (max_sim_s is None or stats.sim_s < max_sim_s):
        for _ in range(steps_per_tick):
            for p in processes:
                p.step(step_s)
            stats.sim_s += step_s
        next_tick += wall_tick
        delay = next_tick - time.perf_counter()
        if delay > 0:
            await asyncio.sleep(delay)
        else:
            stats.late_ticks += 1
            if delay < -0.5:
                next_tick = time.perf_counter()  # far behind: do not try to catch up in a burst
            await asyncio.sleep(0)
    stats.wall_s = time.perf_counter() - start
    return stats
