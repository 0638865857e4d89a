"""render://: frames the simulator's renderer draws from the pose an autopilot reports."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from drone_agent.main import open_camera
from drone_agent.sim.camera import CameraEffects, CameraRenderer
from drone_agent.sim.camera.source import RenderedSource, ReportedPose, open_rendered
from drone_agent.sim.world import DEFAULT_WORLD_PATH, World
from drone_agent.vision.fisheye import CameraCalibration, rotation_from_rpy
from skydrop_contracts.geo import GeoPoint


def test_a_rendered_source_needs_the_reported_pose() -> None:
    with pytest.raises(ValueError, match="reported pose"):
        open_rendered(f"render://{DEFAULT_WORLD_PATH}", None)


async def test_rendered_source_draws_what_the_reported_pose_sees() -> None:
    world, cal = World.load(), CameraCalibration.load()
    dest = world.marker_geo("destination")
    pose = ReportedPose(
        GeoPoint(lat=dest.lat, lon=dest.lon, alt_amsl=dest.alt_amsl + 8.0), (0.05, -0.02, 0.3)
    )
    source = RenderedSource(world, cal, lambda: pose, fps=20, effects=CameraEffects.none(), seed=2)
    async with source:
        frame = await source.read(timeout_s=10)
    assert frame is not None
    m = world.marker("destination")
    pos = np.array([m.north_m, m.east_m, world.ground_alt_amsl - dest.alt_amsl - 8.0])
    direct = CameraRenderer(cal, world, effects=CameraEffects.none(), seed=2).render(
        pos, rotation_from_rpy(0.05, -0.02, 0.3)
    )
    assert float(cv2.absdiff(frame.image, direct).mean()) < 1.0
    uri_source = open_camera(f"render://{DEFAULT_WORLD_PATH}?fps=5")
    assert isinstance(uri_source, RenderedSource) and uri_source.period_s == pytest.approx(0.2)
    assert uri_source.pose() is None  # no vehicle, no pose: no frame


def test_a_rendered_view_takes_its_height_from_the_range_finder() -> None:
    """The estimate's altitude drifts (PX4 SIH's by metres on the ground); a real camera's
    view scales with the true height, which the range finder reads: the render follows it,
    over the roof under the vehicle, with the beam tilted by the attitude."""
    world, cal = World.load(), CameraCalibration.load()
    dest = world.marker_geo("destination")
    rpy = (0.05, -0.02, 0.3)
    true = GeoPoint(lat=dest.lat, lon=dest.lon, alt_amsl=dest.alt_amsl + 6.0)
    drifted = true.model_copy(update={"alt_amsl": true.alt_amsl + 2.0})
    source = RenderedSource(world, cal, lambda: None, effects=CameraEffects.none(), seed=2)
    tilt = float(rotation_from_rpy(*rpy)[2, 2])
    at_truth = source.render(ReportedPose(true, rpy), 0.0)
    by_range = source.render(ReportedPose(drifted, rpy, range_m=6.0 / tilt), 0.0)
    by_altitude = source.render(ReportedPose(drifted, rpy), 0.0)
    assert float(cv2.absdiff(by_range, at_truth).mean()) < 1.0
    assert float(cv2.absdiff(by_altitude, at_truth).mean()) > 3.0
    out_of_range = source.render(ReportedPose(drifted, rpy, range_m=120.0), 0.0)
    assert float(cv2.absdiff(out_of_range, by_altitude).mean()) < 1.0


def test_the_range_is_read_from_where_the_agent_mounts_its_range_finder() -> None:
    """The lander takes the reading as the range finder's, 0.22 m below the centre of mass on
    the simulated airframe; read from the centre of mass, the view was that much nearer the
    pad, and with the lens ahead of the centre of mass every fix over the pad fell behind it."""
    world, cal = World.load(), CameraCalibration.load()
    dest = world.marker_geo("destination")
    rpy = (0.04, -0.03, 1.0)
    rotation = rotation_from_rpy(*rpy)
    com = GeoPoint(lat=dest.lat, lon=dest.lon, alt_amsl=dest.alt_amsl + 1.5)
    mounted = RenderedSource(
        world,
        cal,
        lambda: None,
        effects=CameraEffects.none(),
        seed=2,
        rangefinder_position_body_m=(0.0, 0.0, 0.22),
    )
    beam_origin_down = float((rotation @ np.array([0.0, 0.0, 0.22]))[2])
    reading = (1.5 - beam_origin_down) / float(rotation[2, 2])
    at_truth = mounted.render(ReportedPose(com, rpy), 0.0)
    by_range = mounted.render(ReportedPose(com, rpy, range_m=reading), 0.0)
    assert float(cv2.absdiff(by_range, at_truth).mean()) < 1.0
    at_com = RenderedSource(world, cal, lambda: None, effects=CameraEffects.none(), seed=2)
    assert (
        float(
            cv2.absdiff(
                at_com.render(ReportedPose(com, rpy, range_m=reading), 0.0), at_truth
            ).mean()
        )
        > 3.0
    )
