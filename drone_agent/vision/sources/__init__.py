"""Camera sources chosen by URI (the agent's ``camera_source`` setting).

=============================================  ==========================================
``http://host:port/stream.mjpg`` (https too)   MJPEG over HTTP: IP cameras, the simulator
``rtsp://...``, ``file:///path``, a file path  OpenCV (FFmpeg): RTSP streams, video files
``/dev/video0``, ``0``, ``v4l2:///dev/video2``  a V4L2 camera
=============================================  ==========================================

``render:///path/world.toml`` (the simulator's view from the autopilot's reported pose, for
PX4 SITL) is the simulator's: ``drone_agent.sim.camera.source``, opened by the agent's
``open_camera`` so that the flight vision never imports the simulator.
"""

from __future__ import annotations

from pathlib import Path
from urllib.parse import urlparse

from drone_agent.vision.sources.base import Frame, FrameSource, SourceError


def open_source(uri: str) -> FrameSource:
    """The source a URI names (not started yet: ``await source.start()`` or ``async with``)."""
    uri = uri.strip()
    parsed = urlparse(uri)
    scheme = parsed.scheme.lower()
    if scheme in ("http", "https"):
        from drone_agent.vision.sources.mjpeg import MjpegSource

        return MjpegSource(uri)
    if scheme in ("rtsp", "rtsps"):
        from drone_agent.vision.sources.opencv import OpenCvSource

        return OpenCvSource(uri)
    if scheme == "v4l2" or uri.isdigit() or uri.startswith("/dev/video"):
        from drone_agent.vision.sources.v4l2 import V4l2Source

        return V4l2Source(parsed.path if scheme == "v4l2" else uri)
    if scheme == "render":
        raise ValueError("render:// is the simulator's camera: the agent's open_camera opens it")
    path = parsed.path if scheme == "file" else uri
    if scheme in ("", "file") and Path(path).is_file():
        from drone_agent.vision.sources.opencv import OpenCvSource

        return OpenCvSource(path)
    raise ValueError(
        f"unknown camera source {uri!r}: use an http(s) MJPEG URL, rtsp://, a video file, /dev/videoN or render://world.toml"
    )


__all__ = ["Frame", "FrameSource", "SourceError", "open_source"]
