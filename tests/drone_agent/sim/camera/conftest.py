"""Fixtures for the simulator's camera: the default world and calibration, and a clean renderer."""

from __future__ import annotations

import numpy as np
import pytest

from drone_agent.sim.camera import CameraEffects, CameraRenderer
from drone_agent.sim.world import World
from drone_agent.vision.fisheye import CameraCalibration


@pytest.fixture(scope="package")
def world() -> World:
    return World.load()


@pytest.fixture(scope="package")
def calibration() -> CameraCalibration:
    return CameraCalibration.load()


@pytest.fixture(scope="package")
def clean_renderer(calibration: CameraCalibration, world: World) -> CameraRenderer:
    """A perfect camera (no blur, noise, exposure change) over the default world."""
    return CameraRenderer(calibration, world, effects=CameraEffects.none(), seed=3)


def above(
    world: World, marker: str, height_m: float, north_off_m: float = 0.0, east_off_m: float = 0.0
) -> np.ndarray:
    """A vehicle position ``height_m`` above a marker's surface, offset horizontally."""
    m = world.marker(marker)
    down = world.ground_alt_amsl - m.alt_amsl - height_m
    return np.array([m.north_m + north_off_m, m.east_m + east_off_m, down])
