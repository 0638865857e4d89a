"""Fixtures for the vision tests: the default world, calibration and a clean renderer of it."""

from __future__ import annotations

import numpy as np
import pytest

from drone_agent.sim.camera import CameraEffects, CameraRenderer
from drone_agent.sim.world import World
from drone_agent.vision.fisheye import CameraCalibration
from tests.drone_agent.sim.camera.conftest import calibration, world

__all__ = ["calibration", "world"]  # the camera tests' fixtures, shared

RANGEFINDER_BODY_M = (0.0, 0.0, 0.22)


@pytest.fixture(scope="package")
def renderer(calibration: CameraCalibration, world: World) -> CameraRenderer:
    return CameraRenderer(calibration, world, effects=CameraEffects.none(), seed=11)


def marker_down(world: World, name: str = "destination") -> float:
    return world.ground_alt_amsl - world.marker(name).alt_amsl


def range_reading(position: np.ndarray, R: np.ndarray, surface_down: float) -> float:  # noqa: N803
    """What the downward range finder reads over a flat surface (along the tilted beam)."""
    origin = position + R @ np.array(RANGEFINDER_BODY_M)
    return float((surface_down - origin[2]) / R[2, 2])
