"""Camera sources over real sockets and files, and the pipeline's snapshots."""

from __future__ import annotations

import math
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from drone_agent.sim.camera import CameraEffects
from drone_agent.sim.camera.source import RenderedSource, ReportedPose
from drone_agent.sim.camera.stream import MjpegServer
from drone_agent.sim.world import DEFAULT_WORLD_PATH, World
from drone_agent.vision.config import LandingConfig
from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.detectors.classical import ClassicalDetector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.landing import VehicleSample
from drone_agent.vision.pipeline import VisionPipeline, annotate, snapshot
from drone_agent.vision.sources import SourceError, open_source
from drone_agent.vision.sources.mjpeg import exposure_monotonic
from skydrop_contracts.geo import GeoPoint
from tests.support.narrow import known


def _numbered(n: int) -> np.ndarray:
    img = np.zeros((720, 900, 3), np.uint8)
    img[:, : 100 + 10 * n] = 200
    return img


async def test_mjpeg_source_reads_the_simulators_stream() -> None:
    count = 0

    def provider() -> np.ndarray:
        nonlocal count
        count += 1
        return _numbered(count)

    async with MjpegServer(provider, fps=30) as server:
        async with open_source(server.url) as source:
            frames = [known(await source.read(timeout_s=5)) for _ in range(4)]
    assert [f.seq for f in frames] == sorted({f.seq for f in frames})  # always newer
    widths = [int((f.image[360, :, 0] > 100).sum()) for f in frames]
    assert widths == sorted(widths) and widths[0] >= 100


async def test_mjpeg_frames_carry_the_time_they_were_taken() -> None:
    """The sim stamps each part (X-Timestamp, as mjpg-streamer): a slow render is no latency guess."""
    taken: list[float] = []

    def slow_provider() -> np.ndarray:
        taken.append(time.monotonic())
        time.sleep(0.15)  # rendering and encoding on a loaded machine
        return _numbered(len(taken))

    async with MjpegServer(slow_provider, fps=5) as server:
        async with open_source(server.url) as source:
            frame = await source.read(timeout_s=5)
            arrived = time.monotonic()
    assert frame is not None and frame.stamped
    assert arrived - frame.t_s > 0.14  # taken before the render, not when it arrived
    assert min(abs(frame.t_s - t) for t in taken) < 0.02
    assert exposure_monotonic(b"--x\r\nContent-Type: image/jpeg\r\n\r\n") is None
    assert exposure_monotonic(b"x-timestamp: 12.5\r\n") == pytest.approx(
        12.5 - time.time() + time.monotonic(), abs=0.01
    )


async def test_http_error_is_a_clear_source_error() -> None:
    async with MjpegServer(lambda: _numbered(1)) as server:
        source = open_source(f"http://127.0.0.1:{server.port}/nope")
        with pytest.raises(SourceError, match="HTTP 404"):
            await source.read(timeout_s=5)
        await source.close()


async def test_video_file_source_replays_then_ends(tmp_path: Path) -> None:
    path = tmp_path / "flight.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"MJPG"), 50.0, (900, 720))
    for n in range(6):
        writer.write(_numbered(n))
    writer.release()
    async with open_source(str(path)) as source:
        frames = []
        while (f := await source.read(timeout_s=1.0)) is not None:
            frames.append(f)
    assert len(frames) == 6
    assert frames[-1].t_s - frames[0].t_s >= 5 / 50 * 0.8  # paced at the file's 50 fps
    assert (frames[3].image[360, :, 0] > 100).sum() == pytest.approx(130, abs=4)


async def test_missing_v4l2_device_and_bad_uris() -> None:
    source = open_source("/dev/video97")
    with pytest.raises(SourceError, match="cannot open"):
        await source.read(timeout_s=5)
    await source.close()
    with pytest.raises(ValueError, match="unknown camera source"):
        open_source("ftp://camera")
    with pytest.raises(ValueError, match="open_camera"):
        open_source(f"render://{DEFAULT_WORLD_PATH}")  # the simulator's, not the flight vision's


async def test_pipeline_detects_steps_and_snapshots() -> None:
    world, cal = World.load(), CameraCalibration.load()
    dest = world.marker_geo("destination")
    pose = ReportedPose(
        GeoPoint(lat=dest.lat, lon=dest.lon, alt_amsl=dest.alt_amsl + 4.0), (0.0, 0.0, 0.0)
    )
    calls = 0

    def one_pose() -> ReportedPose | None:  # telemetry stops after the first frame
        nonlocal calls
        calls += 1
        return pose if calls == 1 else None

    source = RenderedSource(world, cal, one_pose, fps=20, effects=CameraEffects.none())
    config = LandingConfig(snapshot_interval_s=5.0)
    async with source:
        vision = VisionPipeline(source, ClassicalDetector(), cal, config)
        assert await source.read(timeout_s=10) is not None
        lander = vision.lander(np.zeros(3), reference=dest)
        sample = VehicleSample.from_geo(
            0.0, pose.position, dest, (0.0, 0.0, 0.0), pose.attitude_rpy_rad, 4.0 - 0.02
        )
        step = await vision.step(lander, sample)
        again = await vision.step(lander, sample)  # no newer frame yet: nothing new detected
        first = await vision.snapshot_jpeg("4.0 m")
        second = await vision.snapshot_jpeg()
    assert step.detected and not again.detected
    assert step.estimate_geo is not None
    assert math.hypot(*known(step.estimate_ned_m)[:2]) < 0.1
    assert first is second  # throttled: one snapshot per interval
    jpeg, w, h = known(first)
    assert (w, h) == (640, 512)
    assert known(cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)).shape == (
        512,
        640,
        3,
    )


def test_annotation_draws_the_detection() -> None:
    img = np.zeros((720, 900, 3), np.uint8)
    d = Detection(box_px=(100, 100, 200, 220), center_px=(150.0, 160.0), score=0.93)
    out = annotate(img, [d], "caption")
    assert out[100, 150].any() and out[160, 150].any() and not img.any()
    jpeg, w, h = snapshot(img, [d], max_width=450)
    assert (w, h) == (450, 360) and jpeg[:2] == b"\xff\xd8"
