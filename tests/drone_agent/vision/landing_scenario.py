"""A kinematic vehicle and a closed landing loop over it, for the lander's tests.

The detector is the renderer's projection of the true marker (what a perfect
detector would return), so the tests exercise the lander's logic, not the network.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from drone_agent.sim.camera import CameraRenderer
from drone_agent.sim.world import World
from drone_agent.vision.config import (
    LandingConfig,
)
from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.fisheye import rotation_from_rpy
from drone_agent.vision.landing import LandingStep, PrecisionLander, VehicleSample
from drone_agent.vision.landing_stages import LanderStage
from skydrop_contracts.enums import EventKind
from tests.support.narrow import known

from .conftest import marker_down, range_reading

DT = 0.05
GEAR_M = 0.30  # centre of mass above the pad when landed (the simulator's default)


class Kinematic:
    """A vehicle whose velocity follows the setpoint with a lag; level flight, fixed heading.

    ``wind`` is a drift its velocity loop does not cancel (no integrator): it lands in ``vel``.
    """

    def __init__(self, pos: np.ndarray, yaw: float = 0.4) -> None:
        self.pos = pos.astype(float)
        self.vel = np.zeros(3)
        self.wind = np.zeros(3)
        self.R = rotation_from_rpy(0.0, 0.0, yaw)
        self.t = 0.0

    def step(self, cmd: np.ndarray) -> None:
        self.vel += (cmd + self.wind - self.vel) * min(1.0, DT / 0.3)
        self.pos += self.vel * DT
        self.t += DT


class Scenario:
    def __init__(
        self,
        renderer: CameraRenderer,
        world: World,
        config: LandingConfig,
        start_off: tuple[float, float, float],
    ) -> None:
        self.renderer, self.world = renderer, world
        m = world.marker("destination")
        self.truth = np.array([m.north_m, m.east_m, marker_down(world)])
        self.vehicle = Kinematic(self.truth + np.array(start_off))
        guess = self.truth + np.array([1.0, -0.5, 0.0])  # dp_n is not exactly the marker
        self.lander = PrecisionLander(config, renderer.calibration, guess, reference=world.origin)
        self.steps: list[LandingStep] = []
        self.track: list[np.ndarray] = []  # the vehicle's true position, every vehicle step
        self.blind = False  # the camera sees nothing
        self.gps_wander_m_s = np.zeros(3)  # the autopilot's position error grows at this rate
        # Below this height the detector's second stage stops confirming the pad: its box comes
        # as a candidate, its centre this far off (a regression, not the H's outline).
        self.unconfirmed_below_m: float | None = None
        self.candidate_shift_px = 25.0

    def stage(self) -> LanderStage:
        """The lander's stage after the latest step."""
        return self.steps[-1].stage

    def nav_error(self) -> np.ndarray:
        return self.gps_wander_m_s * self.vehicle.t

    def sample(self) -> VehicleSample:
        v = self.vehicle
        return VehicleSample(
            v.t,
            v.pos + self.nav_error(),
            v.vel.copy(),
            v.R,
            range_reading(v.pos, v.R, self.truth[2]),
        )

    def detections(self) -> list[Detection]:
        v = self.vehicle
        proj = self.renderer.project_marker("destination", v.pos, v.R)
        if self.blind or not proj.visible or proj.bbox_px is None:
            return []
        c = known(proj.center_px)
        return [Detection(box_px=proj.bbox_px, center_px=(float(c[0]), float(c[1])), score=0.9)]

    def sighting(self) -> tuple[list[Detection], list[Detection]]:
        """The detections and candidates of the frame now."""
        found = self.detections()
        height = self.truth[2] - self.vehicle.pos[2]
        if self.unconfirmed_below_m is None or height >= self.unconfirmed_below_m:
            return found, []
        shift = self.candidate_shift_px
        return [], [replace(d, center_px=(d.center_px[0] + shift, d.center_px[1])) for d in found]

    def run(self, seconds: float, until_done: bool = True, every: int = 1) -> LandingStep:
        """``every``: the lander steps once every that many vehicle steps; its command holds."""
        step = None
        for i in range(int(seconds / DT)):
            if step is None or i % every == 0:
                detections, candidates = self.sighting()
                step = self.lander.update(self.sample(), detections, candidates=candidates)
                self.steps.append(step)
                if until_done and step.done:
                    break
            v = self.vehicle
            before = v.pos.copy()
            v.step(step.velocity_ned_m_s)
            self.track.append(v.pos.copy())
            if v.pos[2] >= self.truth[2] - GEAR_M:  # the pad stops it, and it does not slide
                v.pos[:] = (before[0], before[1], self.truth[2] - GEAR_M)
                v.vel[:] = 0.0
        assert step is not None
        return step

    def events(self, kind: EventKind) -> list[tuple[EventKind, str, dict]]:
        return [e for s in self.steps for e in s.events if e[0] is kind]
