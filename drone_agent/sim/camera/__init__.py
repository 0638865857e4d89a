"""The simulator's downward fisheye camera: scene, renderer, effects and MJPEG stream."""

from drone_agent.sim.camera.effects import CameraEffects
from drone_agent.sim.camera.projection import MarkerProjection, perturbed_calibration
from drone_agent.sim.camera.renderer import CameraRenderer
from drone_agent.sim.camera.scene import Scene

__all__ = ["CameraEffects", "CameraRenderer", "MarkerProjection", "Scene", "perturbed_calibration"]
