"""``skydrop-agent``: the composition root of the mission computer.

Reads the settings once (defaults < ``--config`` TOML < ``SKYDROP_AGENT_*``
environment < flags), builds the MAVSDK vehicle and the outbox, and runs the
agent until SIGINT or SIGTERM. Example against the simulator::

    skydrop-agent --autopilot udpin://0.0.0.0:14540 \\
        --gcs-url ws://127.0.0.1:8000/api/agent/link --token "$SKYDROP_AGENT_TOKEN"
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import signal
import sys
from pathlib import Path
from urllib.parse import urlparse

import structlog
from pydantic import SecretStr, ValidationError

from drone_agent.vision.detectors import Detector, make_detector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.sources import FrameSource, open_source

from .agent import Agent
from .camera import Camera
from .config import AgentSettings, VisionSettings, load_settings
from .mission.vision_landing import VisionLanding
from .outbox import Outbox
from .vehicle.base import Vehicle
from .vehicle.mavsdk import MavsdkVehicle

log = structlog.get_logger("drone_agent")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="skydrop-agent", description="Skydrop mission computer (one per vehicle)."
    )
    p.add_argument(
        "--config", type=Path, help="TOML config file (see drone_agent/config.py for every key)"
    )
    p.add_argument(
        "--autopilot",
        dest="autopilot_url",
        help="MAVSDK URL, default udpin://0.0.0.0:14540 (PX4 SITL)",
    )
    p.add_argument(
        "--gcs-url", dest="gcs_url", help="GCS agent link, e.g. ws://127.0.0.1:8000/api/agent/link"
    )
    p.add_argument("--token", dest="token", help="vehicle token (prefer SKYDROP_AGENT_TOKEN)")
    p.add_argument(
        "--camera",
        dest="camera_source",
        help="camera: /dev/videoN, video file, MJPEG (http://…/stream.mjpg) or RTSP URL, "
        "render://world.toml; enables the vision landing",
    )
    p.add_argument(
        "--detector",
        choices=["ssd", "classical"],
        help="H-pad detector (default ssd; classical when the SSD model is missing)",
    )
    p.add_argument(
        "--state-dir", dest="state_dir", type=Path, help="where the outbox database lives"
    )
    p.add_argument("--log-level", dest="log_level", choices=["debug", "info", "warning", "error"])
    p.add_argument(
        "--log-json", dest="log_json", action="store_const", const=True, help="JSON log lines"
    )
    return p.parse_args(argv)


def configure_logging(settings: AgentSettings) -> None:
    level = getattr(logging, settings.log_level.upper())
    renderer = (
        structlog.processors.JSONRenderer()
        if settings.log_json
        else structlog.dev.ConsoleRenderer(colors=False)
    )
    structlog.configure(
        processors=[
            structlog.contextvars.merge_contextvars,
            structlog.processors.add_log_level,
            structlog.processors.TimeStamper(fmt="iso", utc=True),
            structlog.processors.format_exc_info,
            renderer,
        ],
        wrapper_class=structlog.make_filtering_bound_logger(level),
        logger_factory=structlog.PrintLoggerFactory(file=sys.stderr),
    )


def build_detector(
    vision: VisionSettings, calibration: CameraCalibration
) -> tuple[Detector, str | None]:
    """The configured detector, or the fallback when it cannot load; the second value says why."""
    options: dict[str, object] = {"lens": calibration.model}
    if vision.detector == "ssd":
        options["threads"] = vision.detector_threads
        if vision.model_path is not None:
            options["model_path"] = vision.model_path
        if vision.verifier_path is not None:
            options["verifier_path"] = vision.verifier_path
    try:
        return make_detector(vision.detector, **options), None
    except (OSError, ValueError, RuntimeError) as exc:  # no model file, or onnxruntime refuses it
        if vision.fallback_detector == "none":
            raise ValueError(f"detector {vision.detector} cannot load: {exc}") from exc
        note = f"detector {vision.detector} unavailable ({exc}): using {vision.fallback_detector}"
        return make_detector(vision.fallback_detector, lens=calibration.model), note


def open_camera(
    uri: str,
    vehicle: Vehicle | None = None,
    rangefinder_position_body_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> FrameSource:
    """The camera a URI names; ``render://`` is the simulator's view from ``vehicle``'s pose.

    PX4 SITL has no camera, so ``render://`` draws one from the pose the autopilot reports,
    at the height its range finder reads from where the landing has it mounted.
    The simulator is imported here and only then: the flight vision never depends on it.
    """
    if urlparse(uri.strip()).scheme.lower() != "render":
        return open_source(uri)
    from .sim.camera.source import ReportedPose, open_rendered

    def reported_pose() -> ReportedPose | None:
        st = vehicle.state() if vehicle is not None else None
        if st is None or st.position is None or st.attitude_rpy_rad is None:
            return None
        return ReportedPose(st.position, st.attitude_rpy_rad, st.range_m)

    return open_rendered(uri, reported_pose, rangefinder_position_body_m)


def build_vision_landing(settings: AgentSettings, vehicle: Vehicle) -> VisionLanding | None:
    """The vision landing, when a camera is configured (else the agent lands by position)."""
    uri = settings.camera_source
    if uri is None:
        return None

    def source() -> FrameSource:
        return open_camera(uri, vehicle, settings.landing.rangefinder_position_body_m)

    calibration = CameraCalibration.load(settings.vision.calibration)
    detector, note = build_detector(settings.vision, calibration)
    camera = Camera(
        source,
        detector,
        idle_close_s=settings.vision.camera_idle_s,
        snapshot_timeout_s=settings.vision.snapshot_timeout_s,
    )
    return VisionLanding(
        camera,
        calibration,
        settings.landing,
        home_landing=settings.vision.home_landing,
        camera_latency_s=settings.vision.camera_latency_s,
        note=note,
    )


async def run(settings: AgentSettings) -> None:
    vehicle = MavsdkVehicle(
        settings.autopilot_url,
        mode_switch_retries=settings.flight.mode_switch_retries,
        mode_switch_wait_s=settings.flight.mode_switch_wait_s,
        release_timeout_s=settings.drop.release_timeout_s,
    )
    vision = build_vision_landing(settings, vehicle)
    outbox = await Outbox.open(settings.state_dir / "agent.sqlite3")
    agent = Agent(settings, vehicle, outbox, vision)
    task = asyncio.current_task()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, task.cancel)  # type: ignore[union-attr]
    log.info(
        "agent starting",
        autopilot=settings.autopilot_url,
        gcs=settings.gcs_url,
        camera=settings.camera_source,
        detector=vision.camera.detector.name if vision else None,
    )
    try:
        await agent.run()
    except asyncio.CancelledError:
        log.info("agent stopping")
    finally:
        if vision is not None:
            await vision.close()
        await vehicle.close()
        await outbox.close()


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    overrides = {
        k: v for k, v in vars(args).items() if k not in ("config", "detector") and v is not None
    }
    if args.detector is not None:
        overrides["vision"] = {"detector": args.detector}
    if "token" in overrides:
        overrides["token"] = SecretStr(overrides["token"])
    try:
        settings = load_settings(args.config, **overrides)
    except (ValueError, ValidationError) as exc:
        print(f"skydrop-agent: invalid settings: {exc}", file=sys.stderr)
        return 2
    if settings.camera_source is not None:
        try:  # a URI that names no camera stops the agent now, not at the first landing
            open_camera(settings.camera_source)
        except (ValueError, OSError) as exc:
            print(f"skydrop-agent: {exc}", file=sys.stderr)
            return 2
    configure_logging(settings)
    if not settings.token.get_secret_value():
        log.warning("no vehicle token: the GCS will refuse the link (set SKYDROP_AGENT_TOKEN)")
    try:
        asyncio.run(run(settings))
    except (ValueError, OSError) as exc:  # a camera URI, calibration or model that cannot be used
        print(f"skydrop-agent: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
