"""The lock-step vehicle model, sensors and battery, driven directly (no MAVLink)."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from drone_agent.sim.airframe import AirframeConfig, ControlLimits
from drone_agent.sim.battery import Battery, BatteryConfig
from drone_agent.sim.physics import Multicopter, Setpoint
from drone_agent.sim.sensors import Estimator, Gps, NoiseConfig, RangeFinder
from drone_agent.sim.wind import WindConfig, WindModel
from drone_agent.sim.world import World


@pytest.fixture(scope="module")
def world() -> World:
    return World.load()


def fly(mc: Multicopter, seconds: float, dt: float = 0.02) -> None:
    for _ in range(round(seconds / dt)):
        mc.step(dt)


def test_disarmed_vehicle_rests_on_its_gear(world: World) -> None:
    mc = Multicopter(AirframeConfig(), ControlLimits(), world)
    mc.setpoint = Setpoint.velocity(0.0, 0.0, -2.0)
    fly(mc, 2.0)
    s = mc.state
    assert s.on_ground
    assert s.position_ned_m == pytest.approx((0.0, 0.0, -AirframeConfig().gear_height_m))


def test_climbs_to_a_position_within_the_ascent_limit(world: World) -> None:
    mc = Multicopter(AirframeConfig(), ControlLimits(), world)
    mc.armed = True
    mc.setpoint = Setpoint.position(0.0, 0.0, -10.0)
    peak_climb = 0.0
    for _ in range(1000):
        s = mc.step(0.02)
        peak_climb = max(peak_climb, -s.velocity_ned_m_s[2])
    assert s.position_ned_m[2] == pytest.approx(-10.0, abs=0.05)
    assert not s.on_ground
    assert peak_climb <= ControlLimits().z_vel_max_up_m_s + 0.05
    assert s.thrust_n == pytest.approx(s.mass_kg * 9.80665, rel=0.02)


def test_tilts_toward_the_acceleration_and_respects_the_speed_limit(world: World) -> None:
    limits = ControlLimits(xy_vel_max_m_s=6.0)
    mc = Multicopter(AirframeConfig(), limits, world)
    mc.armed = True
    mc.setpoint = Setpoint.position(0.0, 0.0, -10.0)
    fly(mc, 10.0)
    mc.setpoint = Setpoint.velocity(20.0, 0.0, 0.0)  # offboard asks for more than the limit
    fly(mc, 0.5)
    roll, pitch, _ = mc.state.euler_rad
    assert pitch < math.radians(-5.0)  # nose down to accelerate north
    assert abs(roll) < math.radians(1.0)
    fly(mc, 10.0)
    assert mc.state.velocity_ned_m_s[0] == pytest.approx(6.0, abs=0.1)
    r = mc.state.rotation_ned_body()
    assert isinstance(r, np.ndarray) and r.shape == (3, 3)
    assert r @ r.T == pytest.approx(np.eye(3), abs=1e-9)


def test_wind_pushes_then_the_controller_rejects_it(world: World) -> None:
    wind = WindModel(WindConfig(speed_m_s=10.0, from_direction_deg=270.0), random.Random(1))
    mc = Multicopter(AirframeConfig(), ControlLimits(), world, wind=wind)
    mc.armed = True
    mc.setpoint = Setpoint.position(0.0, 0.0, -15.0)
    fly(mc, 6.0)
    drift = max(abs(mc.state.position_ned_m[1]), 0.0)
    assert drift > 0.2  # blown east (a west wind) before the integrator catches up
    fly(mc, 40.0)
    s = mc.state
    assert abs(s.position_ned_m[1]) < 0.1
    roll, _, _ = s.euler_rad
    assert math.radians(-30.0) < roll < math.radians(-8.0)  # leaning west, into the wind


def test_same_seed_same_flight(world: World) -> None:
    def run(seed: int) -> tuple[float, float, float]:
        wind = WindModel(WindConfig(speed_m_s=6.0, gust_std_m_s=2.0), random.Random(seed))
        mc = Multicopter(AirframeConfig(), ControlLimits(), world, wind=wind)
        mc.armed = True
        mc.setpoint = Setpoint.position(5.0, 5.0, -8.0)
        fly(mc, 10.0)
        return mc.state.position_ned_m

    assert run(4) == run(4)
    assert run(4) != run(5)


def test_range_finder_measures_to_the_roof_under_it(world: World) -> None:
    dest = world.marker("destination")
    mc = Multicopter(AirframeConfig(), ControlLimits(), world)
    lidar = RangeFinder(NoiseConfig.noiseless(), world, random.Random(0))
    on_ground = lidar.read(mc.state)
    assert on_ground.valid and on_ground.distance_m == pytest.approx(0.30 - 0.22)
    mc.armed = True
    mc.setpoint = Setpoint.position(dest.north_m, dest.east_m, -20.0).with_limits(xy=8.0)
    fly(mc, 60.0)
    over_roof = lidar.read(mc.state)
    roof_height = dest.alt_amsl - world.ground_alt_amsl
    assert over_roof.valid
    assert over_roof.distance_m == pytest.approx(20.0 - roof_height - 0.22, abs=0.05)
    high = Multicopter(AirframeConfig(), ControlLimits(), world)
    high.armed = True
    high.setpoint = Setpoint.position(0.0, 0.0, -60.0)
    fly(high, 40.0)
    out = lidar.read(high.state)
    assert not out.valid and out.signal_quality == 0


def test_gps_without_fix_and_with_drift(world: World) -> None:
    mc = Multicopter(AirframeConfig(), ControlLimits(), world)
    no_fix = Gps(NoiseConfig(gps_fix=False), world, random.Random(1))
    assert not no_fix.read(mc.state, 0.1).has_fix
    noise = NoiseConfig(gps_fix_delay_s=0.0, gps_drift_std_m=1.0, gps_horizontal_std_m=0.0)
    gps = Gps(noise, world, random.Random(2))
    est = Estimator(noise, gps, random.Random(3))
    errors = []
    for _ in range(600):
        mc.step(1.0)
        fix = gps.read(mc.state, 1.0)
        errors.append(fix.error_ned_m[0])
    assert fix.has_fix
    assert 0.2 < float(np.std(errors)) < 2.0  # it wanders, slowly
    assert abs(errors[-1] - errors[-2]) < 0.3
    e = est.update(mc.state, 0.1)
    assert e.valid
    assert e.position_ned_m[0] - mc.state.position_ned_m[0] == pytest.approx(
        gps.drift_ned_m[0], abs=0.2
    )


def test_estimate_error_is_small_and_smooth_like_an_ekf_output(world: World) -> None:
    """The EKF's own position error wanders over about a second; it never jumps between steps."""
    mc = Multicopter(AirframeConfig(), ControlLimits(), world)
    noise = NoiseConfig(gps_fix_delay_s=0.0, gps_drift_std_m=0.0, gps_horizontal_std_m=0.3)
    gps = Gps(noise, world, random.Random(2))
    est = Estimator(noise, gps, random.Random(3))
    gps.read(mc.state, 0.0)
    dt = 0.02
    errors = np.array(
        [
            est.update(mc.state, dt).position_ned_m[0] - mc.state.position_ned_m[0]
            for _ in range(20000)
        ]
    )
    assert 0.04 < float(np.std(errors)) < 0.08  # 0.2 of the receiver's white noise
    steps = np.diff(errors)
    assert float(np.std(steps)) < 0.02  # white noise of that size: 0.085 m from step to step
    lag1 = float(np.corrcoef(errors[:-50], errors[50:])[0, 1])  # one second apart
    assert 0.2 < lag1 < 0.6


def test_estimate_velocity_error_wanders_for_seconds_as_px4s_ekf_does(world: World) -> None:
    """PX4 SIH's EKF velocity against its truth: 0.02 m/s per axis, 1/e in 2.5 s. Integrated over
    a 20 s descent that parts from the truth by decimetres, which white noise never would."""
    mc = Multicopter(AirframeConfig(), ControlLimits(), world)
    noise = NoiseConfig(gps_fix_delay_s=0.0)
    gps = Gps(noise, world, random.Random(2))
    est = Estimator(noise, gps, random.Random(3))
    dt = 0.05
    errors = np.array(
        [
            est.update(mc.state, dt).velocity_ned_m_s[0] - mc.state.velocity_ned_m_s[0]
            for _ in range(40000)
        ]
    )
    assert 0.015 < float(np.std(errors)) < 0.025
    lag = round(2.5 / dt)
    assert 0.25 < float(np.corrcoef(errors[:-lag], errors[lag:])[0, 1]) < 0.5  # e^-1 = 0.37
    drift = [abs(float(np.sum(errors[i : i + 400]) * dt)) for i in range(0, 40000, 400)]
    assert 0.04 < float(np.median(drift)) < 0.25  # 20 s of odometry on this velocity


def test_battery_lasts_the_papers_21_minutes_in_hover(world: World) -> None:
    airframe = AirframeConfig()
    mc = Multicopter(airframe, ControlLimits(), world)
    mc.armed = True
    mc.setpoint = Setpoint.position(0.0, 0.0, -10.0)
    fly(mc, 20.0)
    battery = Battery(BatteryConfig(), airframe)
    assert battery.voltage_v == pytest.approx(12 * 4.2, abs=0.1)
    minutes = 0.0
    while battery.remaining > 0.0:
        battery.step(1.0, True, mc.thrust_fraction)
        minutes += 1.0 / 60.0
    assert minutes == pytest.approx(21.0, abs=0.2)
    assert battery.voltage_v < 12 * 3.6
