"""A PX4-faithful simulated delivery hexacopter with a downward fisheye camera.

Layers, the lock-step API and which PX4 behaviours were verified on PX4 SITL: docs/simulator.md.
"""
