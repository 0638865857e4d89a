"""Command latency: ``POST /api/deliveries/{id}/commands`` (hold) → the autopilot reporting the new mode.

Real processes over loopback (``tests/support/system.py``): ``skydrop-gcs``
on SQLite, ``skydrop-sim`` at real-time speed, ``skydrop-agent``. A second
MAVLink client on the simulator's GCS link asks for HEARTBEAT every 20 ms
(PX4 only sends it at 1 Hz by itself) and notes when the custom mode turns
AUTO.LOITER. Each round: hold, measure, wait for the GCS to show the hold,
resume (back to the mission) and wait for its result, so that each hold
meets an idle agent (a hold right after a resume waits for the resume to
finish: up to one heartbeat, 1 s). Target: p95 under 300 ms.

    .venv/bin/python -m benchmarks.command_latency [--rounds 50]

Prints a table and ends with one JSON line.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

from pymavlink import mavutil

from drone_agent.sim.autopilot.modes import NavState
from skydrop_contracts.geo import GeoPoint, LocalProjection
from tests.support.system import GcsProcess, System, default_route

TARGET_P95_MS = 300.0
POLL_S = 0.02


class ModeWatcher(threading.Thread):
    """A second MAVLink client: polls HEARTBEAT and timestamps every custom-mode change."""

    def __init__(self, port: int) -> None:
        super().__init__(daemon=True)
        self.link = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{port}", source_system=251, source_component=190
        )
        self.changes: list[tuple[float, int]] = []
        self.mode: int | None = None
        self.stop = threading.Event()

    def run(self) -> None:
        self.link.wait_heartbeat(timeout=10)
        next_poll = 0.0
        while not self.stop.is_set():
            now = time.perf_counter()
            if now >= next_poll:
                self.link.mav.command_long_send(
                    1, 1, mavutil.mavlink.MAV_CMD_REQUEST_MESSAGE, 0, 0, 0, 0, 0, 0, 0, 0
                )
                next_poll = now + POLL_S
            msg = self.link.recv_match(type="HEARTBEAT", blocking=True, timeout=POLL_S)
            if msg is None or msg.get_srcComponent() != 1:
                continue
            if msg.custom_mode != self.mode:
                self.mode = msg.custom_mode
                self.changes.append((time.perf_counter(), msg.custom_mode))

    async def wait_mode(self, mode: int, after: float, timeout_s: float = 10.0) -> float:
        deadline = time.perf_counter() + timeout_s
        while time.perf_counter() < deadline:
            for t, m in reversed(self.changes):
                if t >= after and m == mode:
                    return t
            await asyncio.sleep(0.005)
        raise TimeoutError(f"mode {mode:#x} not reported within {timeout_s} s")


def long_route() -> list[GeoPoint]:
    """Home, a waypoint 400 m out (so the rounds happen en route), the roof marker."""
    home, _, marker = default_route()
    lat, lon = LocalProjection.at(home).reproject(400.0, -100.0)
    return [home, GeoPoint(lat=lat, lon=lon, alt_amsl=home.alt_amsl + 30.0), marker]


async def wait_state(gcs: GcsProcess, delivery_id: int, state: str) -> None:
    await gcs.api.wait_agent_state(delivery_id, state, 30.0)


async def wait_answered(gcs: GcsProcess, delivery_id: int, command_pk: int) -> None:
    """Until the agent has answered a command: resume ends when the autopilot reports mission
    mode again (its 1 Hz heartbeat), and a hold sent before that would queue behind it."""
    await gcs.api.wait_delivery(
        delivery_id,
        lambda d: any(c["id"] == command_pk and c["status"] != "pending" for c in d["commands"]),
        "the resume's result",
        30.0,
    )


async def run(rounds: int) -> dict[str, object]:
    with tempfile.TemporaryDirectory(prefix="skydrop-latency-") as tmp:
        async with System(Path(tmp), speed=1.0) as system:
            print("starting GCS, simulator and agent …", flush=True)
            gcs = await system.start_gcs()
            sim = await system.start_sim("sim")
            vehicle = await gcs.api.add_vehicle("bench-1")
            await system.start_agent(vehicle, sim, gcs.agent_link_url)
            await gcs.api.wait_vehicle_online(vehicle.id)
            assert sim.gcs_port is not None
            watcher = ModeWatcher(sim.gcs_port)
            watcher.start()
            delivery = await gcs.api.plan_delivery(vehicle.id, long_route(), use_vision=False)
            await gcs.api.start_delivery(delivery["id"])
            await wait_state(gcs, delivery["id"], "enroute")
            print(f"{'round':>5} {'hold → LOITER reported (ms)':>28}", flush=True)
            latencies: list[float] = []
            try:
                for i in range(1, rounds + 1):
                    t0 = time.perf_counter()
                    await gcs.api.command(delivery["id"], "hold")
                    seen = await watcher.wait_mode(NavState.AUTO_LOITER.custom_mode, t0)
                    latencies.append((seen - t0) * 1000.0)
                    print(f"{i:>5} {latencies[-1]:>28.1f}", flush=True)
                    await wait_state(gcs, delivery["id"], "hold")
                    t1 = time.perf_counter()
                    resume = await gcs.api.command(delivery["id"], "resume")
                    await watcher.wait_mode(NavState.AUTO_MISSION.custom_mode, t1)
                    await wait_answered(gcs, delivery["id"], resume["id"])
            finally:
                watcher.stop.set()
    ordered = sorted(latencies)
    p95 = ordered[max(0, int(round(0.95 * len(ordered))) - 1)]
    result: dict[str, object] = {
        "benchmark": "command_latency",
        "rounds": len(latencies),
        "min_ms": round(ordered[0], 1),
        "p50_ms": round(statistics.median(ordered), 1),
        "p95_ms": round(p95, 1),
        "max_ms": round(ordered[-1], 1),
        "target_p95_ms": TARGET_P95_MS,
        "pass": p95 < TARGET_P95_MS,
    }
    print(
        f"\n{'':>5} min {result['min_ms']} ms · median {result['p50_ms']} ms · p95 {result['p95_ms']} ms · max {result['max_ms']} ms (target p95 < {TARGET_P95_MS:.0f} ms)"
    )
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--rounds", type=int, default=50)
    args = parser.parse_args(argv)
    result = asyncio.run(run(args.rounds))
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
