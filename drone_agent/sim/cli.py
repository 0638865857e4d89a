"""``skydrop-sim``: one simulated PX4 delivery hexacopter on UDP, as PX4 SITL would run.

    skydrop-sim                                   # instance 0: API link 14580 -> 14540, GCS 18570 -> 14550
    skydrop-sim --instance 1                      # a second vehicle: 14581 -> 14541, system id 2
    skydrop-sim --speed-factor 5 --wind 6 --gusts 1.5 --seed 3 --no-camera
    skydrop-sim --world my_world.toml --param MPC_XY_CRUISE=8 --truth-port 8770

MAVSDK connects with ``udpin://0.0.0.0:14540`` (plus the instance). The first
stdout line is JSON with the bound ports (``{"event": "ready", ...}``); logs go
to stderr. SIGINT/SIGTERM stop it cleanly.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import logging
import os
import signal
import sys
from pathlib import Path
from typing import Any

import structlog
from pydantic import ValidationError

from drone_agent.sim.config import settings_from_file
from drone_agent.sim.runner import SimProcess, run_realtime
from drone_agent.sim.world import DEFAULT_WORLD_PATH


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="skydrop-sim",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--world", type=Path, default=DEFAULT_WORLD_PATH, help="world file (TOML or YAML)"
    )
    p.add_argument(
        "--home", metavar="LAT,LON", help="boot position (default: the world's origin pad)"
    )
    p.add_argument("--yaw", type=float, help="initial heading, degrees")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--speed-factor",
        type=float,
        help="simulated/wall time (default: $PX4_SIM_SPEED_FACTOR or 1)",
    )
    p.add_argument(
        "--instance", type=int, default=0, help="PX4 SITL instance number (ports, system id)"
    )
    p.add_argument("--system-id", type=int)
    p.add_argument(
        "--api-port", type=int, help="local UDP port of the API/offboard link (default 14580+i)"
    )
    p.add_argument("--api-remote-port", type=int, help="where the API link sends (default 14540+i)")
    p.add_argument("--gcs-port", type=int, help="local UDP port of the GCS link (default 18570+i)")
    p.add_argument("--gcs-remote-port", type=int, help="where the GCS link sends (default 14550)")
    p.add_argument("--no-gcs-link", action="store_true")
    p.add_argument("--wind", type=float, help="mean wind speed, m/s (up to 10)")
    p.add_argument("--wind-from", type=float, help="direction the wind comes from, degrees")
    p.add_argument("--gusts", type=float, help="gust standard deviation, m/s")
    p.add_argument("--gps-noise", type=float, help="GPS white noise per axis, m")
    p.add_argument("--gps-drift", type=float, help="GPS slow drift, m")
    p.add_argument("--no-gps-fix", action="store_true", help="a receiver that never gets a fix")
    p.add_argument(
        "--health-checks-s", type=float, help="seconds after boot before arming is allowed"
    )
    p.add_argument("--camera", dest="camera", action="store_true", default=None)
    p.add_argument("--no-camera", dest="camera", action="store_false")
    p.add_argument("--camera-port", type=int, help="HTTP port of the MJPEG stream (0: free port)")
    p.add_argument("--camera-fps", type=float, help="camera frame rate, wall-clock Hz (up to 30)")
    p.add_argument("--truth-port", type=int, help="HTTP port of the truth endpoint (0: free port)")
    p.add_argument("--no-truth", action="store_true")
    p.add_argument("--truth-log", type=Path, help="JSON-lines truth log")
    p.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE", help="PX4 parameter override"
    )
    p.add_argument("--log-level", default="info")
    return p


def overrides_from_args(args: argparse.Namespace, env: dict[str, str]) -> dict[str, Any]:
    o: dict[str, Any] = {"seed": args.seed}
    speed = args.speed_factor if args.speed_factor is not None else env.get("PX4_SIM_SPEED_FACTOR")
    if speed is not None:
        o["speed_factor"] = float(speed)
    if args.home:
        lat, lon = (float(x) for x in args.home.split(","))
        o["home_lat"], o["home_lon"] = lat, lon
    if args.yaw is not None:
        o["start_yaw_deg"] = args.yaw
    if args.health_checks_s is not None:
        o["health_checks_s"] = args.health_checks_s
    link = {"instance": args.instance, "gcs_link": not args.no_gcs_link}
    for key, value in (
        ("system_id", args.system_id),
        ("api_local_port", args.api_port),
        ("api_remote_port", args.api_remote_port),
        ("gcs_local_port", args.gcs_port),
        ("gcs_remote_port", args.gcs_remote_port),
    ):
        if value is not None:
            link[key] = value
    o["link"] = link
    wind = {
        k: v
        for k, v in (
            ("speed_m_s", args.wind),
            ("from_direction_deg", args.wind_from),
            ("gust_std_m_s", args.gusts),
        )
        if v is not None
    }
    if wind:
        o["wind"] = wind
    noise: dict[str, Any] = {
        k: v
        for k, v in (("gps_horizontal_std_m", args.gps_noise), ("gps_drift_std_m", args.gps_drift))
        if v is not None
    }
    if args.no_gps_fix:
        noise["gps_fix"] = False
    if noise:
        o["noise"] = noise
    camera: dict[str, Any] = {}
    if args.camera is not None:
        camera["enabled"] = args.camera
    if args.camera_port is not None:
        camera["http_port"] = args.camera_port
    if args.camera_fps is not None:
        camera["fps"] = args.camera_fps
    if camera:
        o["camera"] = camera
    o["truth_port"] = (
        None if args.no_truth else (args.truth_port if args.truth_port is not None else 0)
    )
    if args.truth_log:
        o["truth_log"] = args.truth_log
    params = {}
    for item in args.param:
        name, _, value = item.partition("=")
        params[name.strip()] = float(value)
    if params:
        o["params"] = params
    return o


async def _run(process: SimProcess) -> None:
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    await process.start()
    print(json.dumps({"event": "ready", **process.describe()}), flush=True)
    try:
        await run_realtime([process], process.settings.speed_factor, process.settings.step_s, stop)
    finally:
        await process.close()


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    logging.basicConfig(stream=sys.stderr, level=args.log_level.upper(), format="%(message)s")
    structlog.configure(
        logger_factory=structlog.PrintLoggerFactory(sys.stderr),
        wrapper_class=structlog.make_filtering_bound_logger(
            logging.getLevelName(args.log_level.upper())
        ),
    )
    try:
        settings = settings_from_file(args.world, overrides_from_args(args, dict(os.environ)))
        process = SimProcess(settings)
    except (ValueError, ValidationError, OSError) as exc:
        print(f"skydrop-sim: {exc}", file=sys.stderr)
        return 2
    try:
        asyncio.run(_run(process))
    except OSError as exc:  # e.g. a port in use
        print(f"skydrop-sim: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
