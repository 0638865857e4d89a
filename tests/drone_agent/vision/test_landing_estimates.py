"""The lander's marker estimate: false detections, older poses, interpolated samples, range off the roof, GPS wander."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drone_agent.sim.camera import CameraRenderer
from drone_agent.sim.world import World
from drone_agent.vision.config import (
    EstimateFilter,
    EstimateFrame,
    LandingConfig,
)
from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.landing import VehicleSample
from skydrop_contracts.geo import LocalProjection
from tests.support.narrow import known

from .conftest import range_reading
from .landing_scenario import DT, Scenario


def test_a_far_false_detection_does_not_move_the_estimate(
    renderer: CameraRenderer, world: World
) -> None:
    sc = Scenario(renderer, world, LandingConfig(), (0.0, 0.0, -8.0))
    sc.run(1.0, until_done=False)
    before = known(sc.steps[-1].estimate_ned_m).copy()
    true = sc.detections()[0]
    false = Detection(box_px=(10, 10, 40, 40), center_px=(25.0, 25.0), score=0.99)
    step = sc.lander.update(sc.sample(), [false])
    assert not step.detected
    assert np.allclose(known(step.estimate_ned_m), before)
    step = sc.lander.update(sc.sample(), [false, true])  # both seen: the one near the estimate wins
    assert step.detected and np.linalg.norm(known(step.fix_ned_m)[:2] - sc.truth[:2]) < 0.05


def test_a_frame_from_an_older_pose_is_geolocated_from_that_pose(
    renderer: CameraRenderer, world: World
) -> None:
    """A detector that lags: the fix comes from the pose the frame was taken in, the step from now."""
    # The navigation frame: the vehicle is moved here by hand, not by its velocity.
    config = LandingConfig(filter=EstimateFilter.NONE, frame=EstimateFrame.NAVIGATION)
    sc = Scenario(renderer, world, config, (3.0, -2.0, -8.0))
    sc.run(1.0, until_done=False)
    taken, detections = sc.sample(), sc.detections()
    sc.vehicle.pos += np.array([0.5, 0.3, 0.0])  # 0.2 s later at 2.9 m/s
    sc.vehicle.t += 0.2
    now = sc.sample()
    step = sc.lander.update(now, detections, seen=taken)
    assert step.detected and np.linalg.norm(known(step.fix_ned_m)[:2] - sc.truth[:2]) < 0.05
    # ... and the step steers from where the vehicle is now.
    assert step.offset_m == pytest.approx(
        np.hypot(*(sc.truth[:2] - now.position_ned_m[:2])), abs=0.05
    )
    # The same detections taken as if seen now put the marker where the vehicle's move put it.
    stale = sc.lander.update(now, detections)
    assert np.linalg.norm(known(stale.fix_ned_m)[:2] - sc.truth[:2] - [0.5, 0.3]) < 0.05


def test_a_sample_between_two_is_interpolated_in_position_attitude_and_range() -> None:
    a = VehicleSample.from_euler(10.0, (0.0, 0.0, -10.0), (1.0, 0.0, 0.0), 0.0, 0.1, 0.2, 9.8)
    b = VehicleSample.from_euler(10.1, (0.2, 0.4, -10.6), (3.0, 2.0, 0.0), 0.2, 0.1, -0.4, 10.4)
    mid = a.towards(b, 0.25)
    assert mid.t_s == pytest.approx(10.025)
    assert mid.position_ned_m == pytest.approx([0.05, 0.1, -10.15])
    assert mid.velocity_ned_m_s == pytest.approx([1.5, 0.5, 0.0])
    assert mid.range_m == pytest.approx(9.95)
    # A quarter of the turn from a to b, about the turn's own axis (a slerp).
    one = a.R_ned_body.T @ b.R_ned_body
    quarter = a.R_ned_body.T @ mid.R_ned_body
    angle = math.acos((np.trace(one) - 1) / 2)
    assert math.acos((np.trace(quarter) - 1) / 2) == pytest.approx(angle / 4)
    assert np.allclose(quarter @ quarter @ quarter @ quarter, one, atol=1e-9)
    assert a.towards(b, 0.0).R_ned_body == pytest.approx(a.R_ned_body)
    assert a.towards(b, 1.0).R_ned_body == pytest.approx(b.R_ned_body)
    no_range = VehicleSample(b.t_s, b.position_ned_m, b.velocity_ned_m_s, b.R_ned_body, None)
    assert a.towards(no_range, 0.3).range_m == 9.8  # the nearer reading when one is missing
    assert a.towards(no_range, 0.7).range_m is None


def test_vehicle_sample_from_telemetry(world: World) -> None:
    dest = world.marker_geo("destination")
    s = VehicleSample.from_geo(
        1.0, world.origin, dest, (1.0, 0.0, 0.0), (0.0, 0.0, math.pi / 2), 3.0
    )
    m = world.marker("destination")
    assert s.position_ned_m[:2] == pytest.approx([-m.north_m, -m.east_m], abs=0.01)
    assert s.yaw_rad == pytest.approx(math.pi / 2)
    assert s.range_m == 3.0
    assert isinstance(CameraCalibration.load(), CameraCalibration)


def test_a_range_reading_off_the_roof_is_not_the_height(
    renderer: CameraRenderer, world: World
) -> None:
    """Beside the roof the beam meets the ground a storey below: the fix uses the altitude."""
    sc = Scenario(renderer, world, LandingConfig(), (5.0, -6.0, -10.0))
    storey_m = 12.0
    v = sc.vehicle
    sample = VehicleSample(
        v.t, v.pos.copy(), v.vel.copy(), v.R, range_reading(v.pos, v.R, sc.truth[2] + storey_m)
    )
    step = sc.lander.update(sample, sc.detections())
    assert step.detected and step.fix_ned_m is not None
    # The altitude above dp_n (0.0 m here) gives the height; the 22 m range would put it ~6 m off.
    assert np.linalg.norm(step.fix_ned_m[:2] - sc.truth[:2]) < 0.3
    assert step.height_m == pytest.approx(10.0 - 0.2, abs=0.5)


@pytest.mark.parametrize("filter_kind", [EstimateFilter.RELATIVE, EstimateFilter.NONE])
def test_gps_wander_does_not_move_the_estimate_in_the_odometry_frame(
    renderer: CameraRenderer, world: World, filter_kind: EstimateFilter
) -> None:
    """The autopilot's position drifts 4 cm/s (a standalone receiver's wander, fast): the camera's
    marker stays put in the landing's frame, and a position landing goes where PX4's frame has it."""
    wander = np.array([0.03, -0.025, 0.0])
    odometry = Scenario(renderer, world, LandingConfig(filter=filter_kind), (2.0, 1.0, -10.0))
    odometry.gps_wander_m_s = wander
    last = odometry.run(180.0)
    assert last.touchdown and np.hypot(*(odometry.vehicle.pos[:2] - odometry.truth[:2])) < 0.05
    estimates = np.array(
        [s.estimate_ned_m[:2] for s in odometry.steps if s.estimate_ned_m is not None]
    )
    seconds = len(estimates) * DT
    assert seconds > 15.0 and np.linalg.norm(wander) * seconds > 0.6  # it drifted over half a metre
    # The first estimate is in the autopilot's frame of the first sighting; it is kept there.
    first_sighting = odometry.vehicle.t - seconds
    anchored = odometry.truth[:2] + wander[:2] * first_sighting
    assert np.max(np.hypot(*(estimates - anchored).T)) < 0.08  # the fixes from 10 m: a few cm
    # L carried into the autopilot's frame now: the marker where PX4's drifted frame puts it.
    target = LocalProjection.at(world.origin).to_ned(known(last.target_geo))
    in_autopilot = odometry.truth[:2] + odometry.nav_error()[:2]
    assert np.hypot(target.north_m - in_autopilot[0], target.east_m - in_autopilot[1]) < 0.05
    geo = LocalProjection.at(world.origin).to_ned(known(last.estimate_geo))
    assert np.hypot(geo.north_m - anchored[0], geo.east_m - anchored[1]) < 0.05

    # In the autopilot's frame the same landing's estimate slides with the wander.
    config = LandingConfig(filter=filter_kind, frame=EstimateFrame.NAVIGATION)
    navigation = Scenario(renderer, world, config, (2.0, 1.0, -10.0))
    navigation.gps_wander_m_s = wander
    last = navigation.run(180.0)
    # On the pad, less the frame's 4 cm/s wander over the blind last metre flown on a held fix.
    assert last.touchdown and np.hypot(*(navigation.vehicle.pos[:2] - navigation.truth[:2])) < 0.08
    assert np.hypot(*(known(last.estimate_ned_m)[:2] - anchored)) > 0.5
