"""The landing's frame: the autopilot's position until the marker is found, then odometry."""

from __future__ import annotations

import numpy as np

from drone_agent.vision.config import EstimateFrame
from drone_agent.vision.landing_frame import LandingFrame

V = np.array([0.3, -0.2, 0.2])  # slow enough for the odometry to start


def test_before_the_first_sighting_it_is_the_autopilots_frame() -> None:
    frame = LandingFrame(EstimateFrame.ODOMETRY)
    for t, p in ((0.0, [5.0, 1.0, -10.0]), (0.1, [5.3, 0.9, -10.0])):  # a position jump
        assert np.array_equal(frame.track(t, np.array(p), V), p)
    assert np.array_equal(frame.offset_at(0.05), np.zeros(3))
    assert np.array_equal(frame.to_navigation(np.array([1.0, 2.0, 3.0])), [1.0, 2.0, 3.0])


def test_after_it_the_vehicle_moves_by_its_velocity_whatever_the_position_does() -> None:
    frame = LandingFrame(EstimateFrame.ODOMETRY)
    frame.track(0.0, np.array([4.0, 1.0, -10.0]), V)
    frame.start_odometry()
    anchor = np.array([5.0, 1.0, -10.0])
    assert np.array_equal(frame.track(0.1, anchor, V), anchor)  # the frames part here
    wander = np.array([0.2, -0.1, 0.05])  # the GPS error moved between the steps
    here = frame.track(0.2, anchor + V * 0.1 + wander, 3 * V)
    np.testing.assert_allclose(here, anchor + 3 * V * 0.1)  # the newest velocity
    offset = anchor + V * 0.1 + wander - here
    np.testing.assert_allclose(frame.offset_at(0.2), offset)
    # Between two steps the offset is linear; before the oldest and after the newest, the ends.
    np.testing.assert_allclose(frame.offset_at(0.15), offset / 2)
    np.testing.assert_allclose(frame.offset_at(-1.0), np.zeros(3))
    np.testing.assert_allclose(frame.offset_at(9.0), offset)
    point = np.array([7.0, 0.0, -1.0])
    np.testing.assert_allclose(frame.to_landing(0.2, frame.to_navigation(point)), point)


def test_the_navigation_kind_never_leaves_the_autopilots_frame() -> None:
    frame = LandingFrame(EstimateFrame.NAVIGATION)
    frame.track(0.0, np.zeros(3), V)
    frame.start_odometry()
    for t in (0.1, 0.2):
        assert np.array_equal(frame.track(t, np.array([0.4, t, 0.0]), V), [0.4, t, 0.0])
    assert np.array_equal(frame.offset_at(0.2), np.zeros(3))


def test_the_odometry_starts_only_once_the_vehicle_is_slow() -> None:
    """Across the approach's deceleration a step's velocity misstates the step's motion."""
    frame = LandingFrame(EstimateFrame.ODOMETRY)
    frame.start_odometry()
    fast = np.array([2.0, 1.0, 0.0])
    assert np.array_equal(frame.track(0.0, np.zeros(3), fast), np.zeros(3))
    assert np.array_equal(frame.track(0.1, np.array([0.3, 0.1, 0.0]), V), [0.3, 0.1, 0.0])
    here = frame.track(0.2, np.array([9.0, 9.0, 0.0]), V)  # from the slow step on: velocity
    np.testing.assert_allclose(here, np.array([0.3, 0.1, 0.0]) + V * 0.1)
