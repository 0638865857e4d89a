"""The PD law, the descent profiles and the estimate filters.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from drone_agent.vision.config import DescentProfile, EstimateFilter, LandingConfig
from drone_agent.vision.filters import KalmanFix, LatestFix, RelativeKalman, make_filter
from drone_agent.vision.guidance import descent_speed, heading_rotation, horizontal_velocity
from tests.support.narrow import known


def test_pd_law_applies_per_axis_gains_in_the_heading_frame() -> None:
    cfg = LandingConfig(kp=(1.0, 0.5), kd=(0.0, 0.0), max_horizontal_speed_m_s=10.0)
    # Heading east: forward is east, right is south. An error 2 m east is all "forward".
    v = horizontal_velocity(cfg, np.array([0.0, 2.0]), np.zeros(2), math.pi / 2)
    assert v == pytest.approx([0.0, 2.0], abs=1e-9)
    # An error 2 m north is to the left (negative right): the right gain applies.
    v = horizontal_velocity(cfg, np.array([2.0, 0.0]), np.zeros(2), math.pi / 2)
    assert v == pytest.approx([1.0, 0.0], abs=1e-9)
    cfg = LandingConfig(kp=(0.0, 0.0), kd=(0.5, 0.5))
    v = horizontal_velocity(
        cfg, np.zeros(2), np.array([1.0, -1.0]), 0.3
    )  # damping opposes the motion
    assert v == pytest.approx([-0.5, 0.5], abs=1e-9)
    assert np.allclose(heading_rotation(0.7) @ heading_rotation(0.7).T, np.eye(2))


def test_speed_is_limited() -> None:
    cfg = LandingConfig(max_horizontal_speed_m_s=1.5)
    v = horizontal_velocity(cfg, np.array([30.0, 40.0]), np.zeros(2), 0.0)
    assert float(np.hypot(*v)) == pytest.approx(1.5)
    assert v[1] / v[0] == pytest.approx(40 / 30)


def test_paper_profile() -> None:
    cfg = LandingConfig()
    assert cfg.profile is DescentProfile.PAPER
    assert descent_speed(cfg, 6.0, 10.0) == 0.1
    assert descent_speed(cfg, 5.0, 10.0) == 0.5
    assert descent_speed(cfg, 0.2, 0.3) == 0.3
    # The last metre, the last stage included, only over the pad (PX4's acceptance radius) ...
    assert descent_speed(cfg, 0.3, 0.8) == 0.0
    assert descent_speed(cfg, 0.3, 0.2) == 0.0
    assert descent_speed(cfg, 0.3, 0.2, gate=False) == 0.3  # (the lander's gate timeout)
    assert descent_speed(cfg, 0.15, 0.8) == 0.5
    assert descent_speed(cfg, 0.3, 1.5) == 0.5
    # ... unless turned off: the paper's profile exactly.
    assert descent_speed(LandingConfig(final_gate_m=0.0), 0.3, 0.8) == 0.5


def test_gated_profile_holds_until_inside_the_gate() -> None:
    cfg = LandingConfig(profile=DescentProfile.GATED)
    assert descent_speed(cfg, 2.0, 10.0) == 0.0  # gate at 10 m: 0.15 + 1.2 = 1.35 m
    assert descent_speed(cfg, 1.0, 10.0) == pytest.approx(1.0)
    assert descent_speed(cfg, 0.1, 2.0) == pytest.approx(0.4)
    assert descent_speed(cfg, 0.3, 1.0) == 0.0  # gate at 1 m: 0.27 m
    assert descent_speed(cfg, 0.3, 0.25) == 0.0  # gate at 0.25 m: 0.18 m
    assert descent_speed(cfg, 0.1, 0.25) == 0.3  # the last stage
    assert descent_speed(cfg, 0.3, 0.25, gate=False) == 0.3


@pytest.mark.parametrize(
    "bad",
    [
        {"kp": (-1.0, 1.0)},
        {"descent_m_s": 0},
        {"min_score": 2},
        {"setpoint_rate_hz": 1},
        {"profile": "fast"},
        {"unknown": 1},
    ],
)
def test_bad_config_is_refused(bad: dict[str, object]) -> None:
    with pytest.raises(ValidationError):
        LandingConfig(**bad)


def test_kalman_beats_the_latest_fix_on_noisy_fixes_and_rejects_outliers() -> None:
    rng = np.random.default_rng(0)
    truth = np.array([3.0, -2.0, -12.0])
    kf = KalmanFix(0.02, 0.03, 0.012)
    latest = LatestFix()
    err_kf, err_latest, accepted = [], [], 0
    for k in range(200):
        h = 10.0 - k * 0.045
        fix = truth + np.r_[rng.normal(0, 0.03 + 0.012 * h, 2), 0.0]
        if k == 100:
            fix = truth + np.array([6.0, 0.0, 0.0])  # a false detection
            assert kf.update(k / 10, fix, h) is False
        else:
            accepted += kf.update(k / 10, fix, h)
        latest.update(k / 10, fix, h)
        err_kf.append(np.linalg.norm(known(kf.estimate_ned_m)[:2] - truth[:2]))
        err_latest.append(np.linalg.norm(known(latest.estimate_ned_m)[:2] - truth[:2]))
    assert accepted >= 195  # a 99.9 % gate drops almost no genuine fix
    assert np.sqrt(np.mean(np.square(err_kf[20:]))) < 0.5 * np.sqrt(
        np.mean(np.square(err_latest[20:]))
    )
    assert known(kf.estimate_ned_m)[2] == pytest.approx(truth[2])


def test_kalman_follows_a_marker_that_really_moved() -> None:
    kf = KalmanFix(0.02, 0.03, 0.0)
    for k in range(20):
        kf.update(k * 0.1, np.array([0.0, 0.0, 0.0]), 5.0)
    for k in range(20, 40):
        kf.update(k * 0.1, np.array([5.0, 0.0, 0.0]), 5.0)
    assert known(kf.estimate_ned_m)[0] == pytest.approx(5.0, abs=0.05)


def test_relative_filter_is_immune_to_the_drift_of_the_position_estimate() -> None:
    """The vehicle's NED estimate drifts 1 m during the descent; a held estimate must not slide with it."""
    truth = np.array([0.0, 0.0, 0.0])
    absolute, relative = KalmanFix(0.05, 0.03, 0.012), RelativeKalman(0.05, 0.03, 0.012)
    vel = np.array([0.2, -0.1, 0.5])
    for k in range(200):
        t = k * 0.05
        true_pos = np.array([-2.0, 1.0, -10.0]) + vel * t
        drift = np.array([0.005 * k, 0.0, 0.0])  # 1 m over 10 s
        est_pos = true_pos + drift
        for f in (absolute, relative):
            f.predict(t, est_pos, vel)
        if k < 150:  # then the pad overfills the view: no more fixes
            fix = (
                truth + drift
            )  # what vision measures: lens offset + χ_rel from the drifted position
            absolute.update(t, fix, 10.0 - 0.5 * t)
            relative.update(t, fix, 10.0 - 0.5 * t)
    # The guidance steers by estimate - estimated position; the truth is marker - true position.
    want = truth[:2] - true_pos[:2]
    assert np.linalg.norm((relative.estimate_ned_m - est_pos)[:2] - want) < 0.03
    assert np.linalg.norm((absolute.estimate_ned_m - est_pos)[:2] - want) > 0.2


def test_a_late_fix_reaches_the_relative_filter_without_the_position_noise_since_its_frame() -> (
    None
):
    """A frame detected 0.1 s after it was taken: its offset is carried to now by the velocity.

    The position estimate jumped 0.3 m in between (a GPS update); subtracting today's position
    from the fix would put that jump into the relative estimate.
    """
    marker = np.array([1.0, 2.0, 0.0])
    vel = np.array([0.5, 0.0, 0.2])
    relative = RelativeKalman(0.05, 0.03, 0.012)
    seen_t, seen_pos = 0.0, np.array([0.0, 0.0, -8.0])
    relative.predict(seen_t, seen_pos, vel)
    relative.update(seen_t, marker, 8.0)
    jump = np.array([0.3, -0.3, 0.0])
    now_t = 0.1
    now_pos = seen_pos + vel * now_t + jump
    relative.predict(now_t, now_pos, vel)
    relative.update(now_t, marker, 8.0, seen_from=(seen_t, seen_pos))
    # The offset the guidance flies on is the true one: marker - where the vehicle really is.
    want = marker[:2] - (seen_pos + vel * now_t)[:2]
    assert (relative.estimate_ned_m - now_pos)[:2] == pytest.approx(want, abs=1e-6)
    naive = RelativeKalman(0.05, 0.03, 0.012)
    naive.predict(seen_t, seen_pos, vel)
    naive.update(seen_t, marker, 8.0)
    naive.predict(now_t, now_pos, vel)
    naive.update(now_t, marker, 8.0)
    assert np.linalg.norm((naive.estimate_ned_m - now_pos)[:2] - want) > 0.1


def test_filter_choice() -> None:
    assert isinstance(make_filter(LandingConfig(filter=EstimateFilter.NONE)), LatestFix)
    assert isinstance(make_filter(LandingConfig(filter=EstimateFilter.KALMAN)), KalmanFix)
    assert isinstance(make_filter(LandingConfig(filter=EstimateFilter.RELATIVE)), RelativeKalman)
