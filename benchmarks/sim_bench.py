"""Simulator speed: camera render time per 900x720 frame, and vehicles one core keeps in real time.

    python benchmarks/sim_bench.py [--frames 60] [--max-vehicles 40] [--seconds 5]

1. Render: ``CameraRenderer.render`` of the default world from poses along a
   descent onto the destination marker (default effects), single-threaded
   (OpenCV limited to one thread). Target: median < 10 ms.
2. Fleet: N complete vehicles (``SimProcess``: physics, sensors, PX4 logic,
   both MAVLink links streaming at PX4's rates to UDP, cameras off), armed,
   taking off and hovering, stepped on one thread. Their CPU time per
   simulated second says how many one core keeps in real time (CPU time, not
   wall time, so a busy shared machine does not skew it). ``--realtime`` also
   runs them on the real-time loop and reports the real-time factor reached.
   Target: >= 20.

Both figures are CPU time of the benchmark's one thread: what one core spends,
whatever else the machine is doing.

Prints a table per part, progress on the way, and one JSON line last.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import os
import socket
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import cv2  # noqa: E402
import numpy as np  # noqa: E402
from pymavlink.dialects.v20 import common as mav  # noqa: E402

from drone_agent.sim.camera import CameraRenderer  # noqa: E402
from drone_agent.sim.config import CameraSettings, LinkSettings, SimSettings  # noqa: E402
from drone_agent.sim.rotation import quat_from_euler, quat_to_mat  # noqa: E402
from drone_agent.sim.runner import SimProcess, run_realtime  # noqa: E402
from drone_agent.sim.world import World  # noqa: E402
from drone_agent.vision.fisheye import CameraCalibration  # noqa: E402
from tests.support.services import free_port  # noqa: E402

RENDER_TARGET_MS = 10.0
FLEET_TARGET = 20


def bench_render(frames: int) -> dict[str, float]:
    cv2.setNumThreads(1)
    world = World.load()
    renderer = CameraRenderer(CameraCalibration.load(), world, seed=0)
    marker = world.marker("destination")
    roof_down = world.ground_alt_amsl - marker.alt_amsl
    times = []
    for i in range(frames):
        h = 15.0 - 14.0 * i / max(frames - 1, 1)
        pos = np.array(
            [
                marker.north_m + 2.0 * math.sin(i / 7),
                marker.east_m + 1.5 * math.cos(i / 5),
                roof_down - h,
            ]
        )
        rot = np.array(
            quat_to_mat(
                quat_from_euler(
                    math.radians(3 * math.sin(i)), math.radians(-4 * math.cos(i / 3)), i / 20
                )
            )
        )
        t0 = time.thread_time()
        renderer.render(pos, rot, i / 30.0)
        times.append((time.thread_time() - t0) * 1000.0)
        if (i + 1) % 20 == 0:
            print(f"  render {i + 1}/{frames}", file=sys.stderr, flush=True)
    times = times[3:]  # the first frames build texture atlases
    return {
        "median_ms": statistics.median(times),
        "p95_ms": sorted(times)[max(0, math.ceil(0.95 * len(times)) - 1)],  # nearest rank
        "frames": len(times),
    }


def _fleet_settings(i: int) -> SimSettings:
    link = LinkSettings(
        instance=i,
        api_local_port=free_port(socket.SOCK_DGRAM),
        api_remote_port=free_port(socket.SOCK_DGRAM),
        gcs_local_port=free_port(socket.SOCK_DGRAM),
        gcs_remote_port=free_port(socket.SOCK_DGRAM),
    )
    return SimSettings(
        seed=i,
        health_checks_s=0.5,
        camera=CameraSettings(enabled=False),
        link=link,
        truth_port=None,
    )


async def _fleet_run(n: int, seconds: float, realtime: bool) -> dict[str, float]:
    world = World.load()
    processes = [SimProcess(_fleet_settings(i), world) for i in range(n)]
    for p in processes:
        await p.start()
    for _ in range(300):  # 3 s: boot, GPS fix, checks
        for p in processes:
            p.step(0.01)
    for p in processes:
        p.vehicle.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, (1,))
        p.vehicle.command(
            mav.MAV_CMD_NAV_TAKEOFF,
            (0, 0, 0, math.nan, math.nan, math.nan, world.ground_alt_amsl + 10.0),
        )
    cpu0 = time.thread_time()
    for _ in range(round(seconds / 0.01)):
        for p in processes:
            p.step(0.01)
    cpu_per_sim_s = (time.thread_time() - cpu0) / seconds
    row = {"vehicles": n, "cpu_s_per_sim_s": cpu_per_sim_s, "capacity_one_core": n / cpu_per_sim_s}
    if realtime:
        stats = await run_realtime(processes, 1.0, 0.01, asyncio.Event(), max_sim_s=seconds)
        row["realtime_factor"] = stats.realtime_factor
    airborne = sum(1 for p in processes if not p.vehicle.commander.landed)
    for p in processes:
        await p.close()
    if airborne < n:
        raise RuntimeError(f"only {airborne}/{n} vehicles took off")
    return row


def bench_fleet(sizes: list[int], seconds: float, realtime: bool) -> list[dict[str, float]]:
    rows = []
    for n in sizes:
        row = asyncio.run(_fleet_run(n, seconds, realtime))
        rows.append(row)
        extra = f", real-time factor {row['realtime_factor']:.2f}" if realtime else ""
        print(
            f"  fleet {n:3d} vehicles: {row['cpu_s_per_sim_s']:.3f} CPU s per simulated s{extra}",
            file=sys.stderr,
            flush=True,
        )
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--fleet", type=int, nargs="+", default=[1, 10, 20])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument(
        "--realtime", action="store_true", help="also run the fleet on the real-time loop"
    )
    args = ap.parse_args()
    render = bench_render(args.frames)
    print("\ncamera render, 900x720, one thread (CPU time)")
    print(f"{'frames':>8} {'median ms':>10} {'p95 ms':>8} {'target ms':>10}")
    print(
        f"{render['frames']:>8} {render['median_ms']:>10.2f} {render['p95_ms']:>8.2f} {RENDER_TARGET_MS:>10.1f}"
    )
    rows = bench_fleet(args.fleet, args.seconds, args.realtime)
    print("\nvehicles, cameras off, MAVLink streaming, one thread")
    print(
        f"{'vehicles':>9} {'CPU s/sim s':>12} {'one core keeps':>15}"
        + (f" {'rt factor':>10}" if args.realtime else "")
    )
    for r in rows:
        rt = f" {r['realtime_factor']:>10.2f}" if args.realtime else ""
        print(
            f"{r['vehicles']:>9} {r['cpu_s_per_sim_s']:>12.3f} {r['capacity_one_core']:>15.1f}{rt}"
        )
    capacity = int(min(r["capacity_one_core"] for r in rows if r["vehicles"] == max(args.fleet)))
    print(f"one core keeps {capacity} vehicles in real time (target >= {FLEET_TARGET})")
    print(
        json.dumps(
            {
                "render_median_ms": round(render["median_ms"], 2),
                "render_p95_ms": round(render["p95_ms"], 2),
                "render_target_ms": RENDER_TARGET_MS,
                "vehicles_realtime_one_core": capacity,
                "vehicles_target": FLEET_TARGET,
                "fleet": [{k: round(v, 4) for k, v in r.items()} for r in rows],
            }
        )
    )


if __name__ == "__main__":
    main()
