"""Guidance: the paper's PD law and the descent profiles. Pure functions, SI units, NED.

Horizontal: ``v = R(ψ) (Kp e + Kd ė)`` with ``e`` the marker minus the
vehicle (north/east), ``ė`` its rate (the marker is still, so ``ė = −v``),
both turned into the heading frame (forward, right) where the diagonal gains
apply, and the result turned back to NED by ``R(ψ)`` and limited in speed.

Vertical (down positive): the paper's stepped profile (with, by default, PX4's
final-approach acceptance radius over the last metre), or a gated profile
that holds height until the horizontal error is inside a gate that shrinks
with height, then descends at a speed proportional to the height.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import math

import numpy as np

from drone_agent.vision.config import DescentProfile, LandingConfig


def heading_rotation(yaw_rad: float) -> np.ndarray:
    """``R(ψ)``: (forward, right) to (north, east)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s], [s, c]])


def horizontal_velocity(
    config: LandingConfig,
    error_ne_m: np.ndarray,
    velocity_ne_m_s: np.ndarray,
    yaw_rad: float,
    max_speed_m_s: float | None = None,
    period_s: float | None = None,
) -> np.ndarray:
    """PD velocity command (north, east), m/s.

    ``period_s``: how long each command stands (the control period in the vehicle's time). A
    command held for T moves the error by Kp T of itself: past about 1 the loop overshoots, past
    2 it diverges, and the vehicle's own velocity lag comes on top. Kp is capped so that Kp T
    stays within ``loop_gain_limit``; at the agent's 20 Hz in real time the cap is far above
    the gains.
    """
    R = heading_rotation(yaw_rad)  # noqa: N806
    e_b = R.T @ np.asarray(error_ne_m, np.float64)
    de_b = R.T @ (-np.asarray(velocity_ne_m_s, np.float64))
    kp = np.asarray(config.kp, np.float64)
    if period_s is not None and period_s > 0.0:
        kp = np.minimum(kp, config.loop_gain_limit / period_s)
    v = R @ (kp * e_b + np.asarray(config.kd) * de_b)
    limit = config.max_horizontal_speed_m_s if max_speed_m_s is None else max_speed_m_s
    speed = float(np.hypot(*v))
    return v * (limit / speed) if speed > limit else v


def descent_speed(
    config: LandingConfig, horizontal_error_m: float, height_m: float, gate: bool = True
) -> float:
    """Down velocity (m/s, positive = descend) for the configured profile.

    The horizontal acceptance gate holds the height while the vehicle is off the pad, down to
    the ground: a gust in the last 0.3 m moves a vehicle half a metre in a second, and the
    paper's unconditional last stage would land it there. ``gate=False`` opens it (the lander's
    timeout on holding).
    """
    if config.profile is DescentProfile.PAPER:
        if (
            gate
            and config.final_gate_m > 0.0
            and height_m <= config.final_gate_height_m
            and horizontal_error_m > config.final_gate_m
        ):
            return 0.0  # PX4's final approach: go down the last metre only over the pad
        if height_m <= config.final_height_m:
            return config.final_descent_m_s
        if horizontal_error_m > config.far_error_m:
            return config.far_descent_m_s
        return config.descent_m_s
    radius = config.gate_min_m + config.gate_per_height * max(height_m, 0.0)
    if gate and horizontal_error_m > radius:
        return 0.0
    if height_m <= config.final_height_m:
        return config.final_descent_m_s
    return float(
        np.clip(
            config.gated_descent_per_height * height_m,
            config.final_descent_m_s,
            config.gated_descent_max_m_s,
        )
    )
