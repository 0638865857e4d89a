"""GCS fan-out benchmark: ``python benchmarks/fanout_bench.py [--agents 500 --rate-hz 10 --subscribers 20]``.

Real ``skydrop-gcs serve`` processes on a temp SQLite database; ``--agents``
lightweight fake agents (one OS process, each agent its own WebSocket speaking
``skydrop_contracts.link``: token, hello, telemetry at ``--rate-hz``) and
``--subscribers`` browser sockets on ``/api/live`` (another OS process). The
latency of a vehicle update is the subscriber's receive time minus the agent's
``Telemetry.ts`` (one machine, one clock). Each sample sent in the measured
window is, for each subscriber, *delivered*, *superseded* (not delivered, but a
newer sample of the same vehicle was) or *lost* (neither); a sample older than
one the subscriber already had is *stale*. Target: p99 ≤ 50 ms, none lost, none
stale, no subscriber cut off.

* ``inprocess``: one GCS process with the in-process hub.
* ``redis``: two GCS processes on one Redis; agents connect to the first,
  browsers to the second, so every message crosses Redis.

Prints progress, a table, and one JSON line last.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import multiprocessing as mp
import os
import re
import subprocess
import sys
import tempfile
import time
import uuid
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

import httpx
import numpy as np
import uvloop
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from gcs_server import migrate  # noqa: E402
from gcs_server.config import Settings  # noqa: E402
from gcs_server.db import create_engine_for, session_factory  # noqa: E402
from gcs_server.schemas.users import UserCreate  # noqa: E402
from gcs_server.schemas.vehicles import VehicleCreate  # noqa: E402
from gcs_server.security import PasswordHasher  # noqa: E402
from gcs_server.services import users, vehicles  # noqa: E402
from gcs_server.services.audit import SYSTEM  # noqa: E402
from skydrop_contracts.enums import AgentState, Role  # noqa: E402
from skydrop_contracts.geo import GeoPoint  # noqa: E402
from skydrop_contracts.link import AGENT_LINK_PATH, PROTOCOL_VERSION, Hello, Telemetry  # noqa: E402
from skydrop_contracts.live import LIVE_PATH  # noqa: E402
from tests.support.services import free_port, tcp_reachable  # noqa: E402

TARGET_P99_MS = 50.0
#: Vehicle, the agent's send time and seq inside a live telemetry message (the agent frame is
#: embedded as sent).
TELEMETRY_SAMPLE = re.compile(
    rb'"vehicle_id":(\d+),"received_at":"[^"]+","telemetry":'
    rb'\{"id":"[0-9a-f]{32}","ts":"([^"]+)","type":"telemetry","seq":(\d+)'
)
DROPPED_COUNT = re.compile(rb'"type":"dropped","count":(\d+)')
PASSWORD = "fanout-bench-password"


@dataclass(frozen=True)
class Plan:
    agents: int
    rate_hz: float
    subscribers: int
    warmup_s: float
    seconds: float
    frame_hz: float


# --------------------------------------------------------------------------- the GCS


def prepare_database(url: str, agents: int) -> tuple[str, list[str]]:
    """Migrate, add an admin and the vehicles; returns the admin's username and the agent tokens."""
    migrate.upgrade(url)

    async def seed() -> list[str]:

        settings = Settings(
            _env_file=None, database_url=url, argon2_time_cost=1, argon2_memory_kib=1024
        )
        engine = create_engine_for(url)
        sessions = session_factory(engine)
        async with sessions() as session:
            admin = UserCreate(username="bench", password=PASSWORD, role=Role.ADMIN)
            await users.create_user(session, PasswordHasher(settings), SYSTEM, admin)
            tokens = []
            for i in range(agents):
                data = VehicleCreate(
                    name=f"bench-{i:03d}", home=GeoPoint(lat=36.3831, lon=127.3663, alt_amsl=72.0)
                )
                tokens.append((await vehicles.register_vehicle(session, settings, SYSTEM, data))[1])
        await engine.dispose()
        return tokens

    return "bench", asyncio.run(seed())


def start_gcs(
    url: str, folder: Path, name: str, redis: tuple[str, str] | None, frame_hz: float
) -> tuple[subprocess.Popen[bytes], str]:
    port = free_port()
    env = {
        **os.environ,
        "SKYDROP_LOG_LEVEL": "warning",
        "SKYDROP_WEB_DIR": str(folder / "no-web"),
        "SKYDROP_ARGON2_TIME_COST": "1",
        "SKYDROP_ARGON2_MEMORY_KIB": "1024",
        "SKYDROP_REDIS_URL": redis[0] if redis else "",
        "SKYDROP_REDIS_PREFIX": redis[1] if redis else "skydrop:",
        "SKYDROP_LIVE_FRAME_HZ": str(frame_hz),
    }
    argv = [sys.executable, "-m", "gcs_server.cli", "--database-url", url, "--data-dir", str(folder / name),
            "serve", "--port", str(port)]  # fmt: skip
    with (folder / f"{name}.log").open("wb") as log:
        process = subprocess.Popen(argv, cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"GCS {name} exited: {(folder / f'{name}.log').read_text()[-2000:]}")
        try:
            if httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=1).status_code == 200:
                return process, f"127.0.0.1:{port}"
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    raise RuntimeError(f"GCS {name} did not start in 120 s")


def machine_ticks() -> tuple[int, int, int]:
    """(busy, steal, total) CPU ticks of the whole machine since boot (/proc/stat)."""
    values = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    idle = values[3] + values[4]
    steal = values[7] if len(values) > 7 else 0
    total = sum(values[:8])
    return total - idle - steal, steal, total


def cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


# --------------------------------------------------------------------------- the load (worker processes)


async def started(ready: Any, go: Any, start_at: Any) -> float:
    """Say this worker is connected, wait for the go, return the shared start time (wall clock)."""
    ready.set()
    await asyncio.to_thread(go.wait)
    return float(start_at.value)


async def _agents(
    address: str, tokens: list[str], plan: Plan, ready: Any, go: Any, start_at: Any, out: Any
) -> None:
    sockets, vehicle_ids = [], []
    for token in tokens:
        ws = await connect(
            f"ws://{address}{AGENT_LINK_PATH}",
            additional_headers={"Authorization": f"Bearer {token}"},
            ping_interval=None,  # a starved load process must not look dead to itself
        )
        await ws.send(
            Hello(
                protocol_version=PROTOCOL_VERSION, agent_version="bench", state=AgentState.IDLE
            ).model_dump_json()
        )
        welcome = json.loads(await ws.recv())
        assert welcome["type"] == "welcome"
        vehicle_ids.append(int(welcome["vehicle_id"]))
        sockets.append(ws)
    t0 = await started(ready, go, start_at)
    window = (t0 + plan.warmup_s, t0 + plan.warmup_s + plan.seconds)
    period = 1.0 / plan.rate_hz

    async def fly(index: int, ws: Any) -> tuple[int, int, int]:
        """(vehicle id, first and last seq sent in the window; none: first > last)."""
        # One real Telemetry message as a template; each send fills in id, ts and seq (the GCS
        # validates every frame in full), so the load costs little CPU of its own.
        template = Telemetry(
            id="ID", ts=datetime.fromtimestamp(0, UTC), seq=0, state=AgentState.ENROUTE,
            autopilot_connected=True, lat_deg=36.38 + index * 1e-4, lon_deg=127.36,
            alt_amsl_m=100.0, battery_pct=80.0, flight_mode="MISSION",
        ).model_dump_json()  # fmt: skip
        head, tail = template.split('"seq":0', 1)
        first, last, seq = 0, -1, 0
        next_at = t0 + period * index / len(sockets)  # phases spread over one period
        while next_at < window[1]:
            await asyncio.sleep(max(0.0, next_at - time.time()))
            seq += 1
            now = datetime.now(UTC)
            frame = head.replace('"ID"', f'"{uuid.uuid4().hex}"', 1).replace(
                '"1970-01-01T00:00:00Z"', f'"{now.isoformat()}"', 1
            )
            await ws.send(f'{frame}"seq":{seq}{tail}')
            if window[0] <= now.timestamp() < window[1]:
                first, last = (first or seq), seq
            next_at += period
        return vehicle_ids[index], first or last + 1, last

    out.put(await asyncio.gather(*(fly(i, ws) for i, ws in enumerate(sockets))))
    await asyncio.sleep(1.5)
    for ws in sockets:
        await ws.close()


async def _browsers(
    address: str, token: str, plan: Plan, ready: Any, go: Any, start_at: Any, out: Any
) -> None:
    latencies: list[float] = []
    dropped = closed = 0
    #: Per subscriber and vehicle: samples of the window received, the newest seq, stale samples.
    counts: list[dict[int, list[int]]] = [{} for _ in range(plan.subscribers)]
    sockets = [
        await connect(f"ws://{address}{LIVE_PATH}?token={token}", max_size=None, ping_interval=None)
        for _ in range(plan.subscribers)
    ]
    for ws in sockets:
        assert json.loads(await ws.recv())[0]["type"] == "state"
    t0 = await started(ready, go, start_at)
    window = (t0 + plan.warmup_s, t0 + plan.warmup_s + plan.seconds)

    async def listen(ws: Any, mine: dict[int, list[int]]) -> None:
        nonlocal dropped, closed
        frames = 0
        while time.time() < window[1] + 1.0:
            try:
                async with asyncio.timeout(window[1] + 1.0 - time.time()):
                    raw = await ws.recv(decode=False)
            except TimeoutError:
                return
            except ConnectionClosed:
                closed += 1  # e.g. cut off by the GCS as too slow (1013)
                return
            now = time.time()
            # A regex over the frame instead of decoding every message: the probe must cost
            # less than what it measures. Every 50th frame is decoded in full to check the
            # regex finds exactly the telemetry there is.
            samples = TELEMETRY_SAMPLE.findall(raw)
            frames += 1
            if frames % 50 == 0:
                decoded = json.loads(raw)
                assert len(samples) == sum(1 for m in decoded if m["type"] == "telemetry")
            for vehicle, stamp, seq_text in samples:
                seq = int(seq_text)
                entry = mine.get(int(vehicle))
                if entry is None:
                    entry = mine[int(vehicle)] = [0, 0, 0]
                if seq <= entry[1]:
                    entry[2] += 1  # older than what this subscriber already had
                    continue
                entry[1] = seq
                sent = datetime.fromisoformat(stamp.decode()).timestamp()
                if window[0] <= sent < window[1]:
                    entry[0] += 1
                    latencies.append((now - sent) * 1000.0)
            dropped += sum(int(count) for count in DROPPED_COUNT.findall(raw))

    await asyncio.gather(*(listen(ws, mine) for ws, mine in zip(sockets, counts, strict=True)))
    out.put((np.asarray(latencies, dtype=np.float64).tobytes(), dropped, closed, counts))
    for ws in sockets:
        await ws.close()


def account(sent: list[tuple[int, int, int]], counts: list[dict[int, list[int]]]) -> dict[str, int]:
    """Each window sample, per subscriber: delivered, superseded (a newer one of its vehicle
    was delivered) or lost; and the stale samples (older than one already delivered)."""
    totals = {"expected": 0, "delivered": 0, "superseded": 0, "lost": 0, "stale": 0}
    for mine in counts:
        for vehicle_id, first, last in sent:
            delivered, newest, stale = mine.get(vehicle_id, (0, 0, 0))
            in_window = last - first + 1
            lost = max(0, last - max(newest, first - 1))
            totals["expected"] += in_window
            totals["delivered"] += delivered
            totals["lost"] += lost
            totals["superseded"] += in_window - delivered - lost
            totals["stale"] += stale
    return totals


def agents_worker(*args: Any) -> None:
    uvloop.run(_agents(*args))


def browsers_worker(*args: Any) -> None:
    uvloop.run(_browsers(*args))


# --------------------------------------------------------------------------- one run


def login(address: str, username: str) -> str:
    response = httpx.post(
        f"http://{address}/api/auth/login", json={"username": username, "password": PASSWORD}
    )
    response.raise_for_status()
    return str(response.json()["access_token"])


def run(hub: str, plan: Plan, redis_url: str) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix=f"fanout-{hub}-") as tmp:
        folder = Path(tmp)
        url = f"sqlite:///{folder / 'gcs.sqlite3'}"
        username, tokens = prepare_database(url, plan.agents)
        redis = (redis_url, f"fanout-bench-{uuid.uuid4().hex[:8]}:") if hub == "redis" else None
        processes = [start_gcs(url, folder, "gcs-a", redis, plan.frame_hz)]
        if hub == "redis":
            processes.append(start_gcs(url, folder, "gcs-b", redis, plan.frame_hz))
        agent_address, browser_address = processes[0][1], processes[-1][1]
        context = mp.get_context("spawn")
        start_at = context.Value("d", 0.0)
        agents_ready, browsers_ready, go = context.Event(), context.Event(), context.Event()
        agents_out, browsers_out = context.Queue(), context.Queue()
        workers = [
            context.Process(target=browsers_worker, args=(browser_address, login(browser_address, username), plan,
                                                          browsers_ready, go, start_at, browsers_out)),
            context.Process(target=agents_worker, args=(agent_address, tokens, plan, agents_ready, go, start_at, agents_out)),
        ]  # fmt: skip
        try:
            for worker in workers:
                worker.start()
            if not (agents_ready.wait(120) and browsers_ready.wait(120)):
                raise RuntimeError("the load processes did not connect in 120 s")
            cpu0 = [cpu_s(p.pid) for p, _ in processes]
            load0 = [cpu_s(w.pid) for w in workers if w.pid is not None]
            machine0 = machine_ticks()
            start_at.value = time.time() + 0.5
            go.set()
            total = plan.warmup_s + plan.seconds
            began = time.monotonic()
            while (elapsed := time.monotonic() - began) < total + 0.5:
                print(
                    f"  [{hub}] {min(elapsed, total):5.1f}/{total:.0f} s",
                    file=sys.stderr,
                    flush=True,
                )
                time.sleep(min(5.0, max(0.1, total + 0.5 - elapsed)))
            sent = agents_out.get(timeout=120)
            raw, dropped, closed, counts = browsers_out.get(timeout=120)
            span_s = total + 0.5
            busy, steal, ticks = (b - a for a, b in zip(machine0, machine_ticks(), strict=True))
            gcs_cpu = (
                sum(cpu_s(p.pid) - c for (p, _), c in zip(processes, cpu0, strict=True)) / span_s
            )
            load_cpu = (
                sum(cpu_s(w.pid) - c for w, c in zip(workers, load0, strict=True) if w.pid) / span_s
            )
        finally:
            for worker in workers:
                worker.join(timeout=15)
                if worker.is_alive():
                    worker.kill()
            for process, _ in processes:
                process.terminate()
                process.wait(timeout=15)
    latencies = np.frombuffer(raw, dtype=np.float64)
    totals = account(sent, counts)
    expected = totals["expected"]

    def pct(q: float) -> float | None:
        return round(float(np.percentile(latencies, q)), 2) if latencies.size else None

    return {
        "hub": hub,
        "gcs_processes": len(processes),
        "sent": sum(last - first + 1 for _, first, last in sent),
        **totals,
        "delivered_pct": round(100.0 * totals["delivered"] / expected, 2) if expected else 0.0,
        # What the GCS told lagging subscribers it superseded (``dropped`` messages).
        "dropped_reported": int(dropped),
        "subscribers_cut_off": int(closed),
        "p50_ms": pct(50),
        "p90_ms": pct(90),
        "p99_ms": pct(99),
        "max_ms": round(float(latencies.max()), 2) if latencies.size else None,
        "gcs_cpu_pct": round(100.0 * gcs_cpu, 1),
        "load_generator_cpu_pct": round(100.0 * load_cpu, 1),
        # The whole machine meanwhile (other users included), % of all cores.
        "machine_busy_pct": round(100.0 * busy / ticks, 1) if ticks else None,
        "machine_steal_pct": round(100.0 * steal / ticks, 1) if ticks else None,
    }


def redis_reachable(url: str) -> bool:
    parsed = urlparse(url)
    return tcp_reachable(parsed.hostname or "127.0.0.1", parsed.port or 6379)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--agents", type=int, default=500)
    parser.add_argument(
        "--rate-hz", type=float, default=10.0, help="telemetry per agent per second"
    )
    parser.add_argument("--subscribers", type=int, default=20)
    parser.add_argument("--seconds", type=float, default=20.0, help="measured seconds")
    parser.add_argument("--warmup", type=float, default=3.0, help="seconds before measuring")
    parser.add_argument(
        "--frame-hz",
        type=float,
        default=Settings.model_fields["live_frame_hz"].default,
        help="the GCS's SKYDROP_LIVE_FRAME_HZ (default: the setting's)",
    )
    parser.add_argument(
        "--hubs", default="inprocess,redis", help="comma-separated: inprocess, redis"
    )
    parser.add_argument(
        "--redis-url", default=os.environ.get("SKYDROP_TEST_REDIS_URL", "redis://127.0.0.1:6379/0")
    )
    args = parser.parse_args(argv)
    plan = Plan(
        args.agents, args.rate_hz, args.subscribers, args.warmup, args.seconds, args.frame_hz
    )
    load = os.getloadavg()[0]
    print(f"fan-out: {plan.agents} agents × {plan.rate_hz:g} Hz → {plan.subscribers} browsers, "
          f"{plan.seconds:g} s measured, frames at {plan.frame_hz:g} Hz "
          f"(load average {load:.1f} on {os.cpu_count()} cores)", file=sys.stderr)  # fmt: skip
    results: dict[str, Any] = {}
    for hub in [h.strip() for h in args.hubs.split(",") if h.strip()]:
        if hub == "redis" and not redis_reachable(args.redis_url):
            print(f"  [redis] skipped: Redis not reachable at {args.redis_url}", file=sys.stderr)
            results[hub] = {"hub": hub, "skipped": "Redis not reachable"}
            continue
        results[hub] = run(hub, plan, args.redis_url)
    header = (f"{'hub':<10}{'GCS':>4}{'sent':>8}{'deliv %':>9}{'supers.':>9}{'lost':>6}{'stale':>6}"
              f"{'p50 ms':>9}{'p90 ms':>9}{'p99 ms':>9}{'max ms':>9}{'CPU %':>7}")  # fmt: skip
    print(header)
    print("-" * len(header))
    for r in results.values():
        if "skipped" in r:
            print(f"{r['hub']:<10}  skipped: {r['skipped']}")
            continue
        if r["p99_ms"] is None:
            print(f"{r['hub']:<10}  nothing received")
            continue
        print(f"{r['hub']:<10}{r['gcs_processes']:>4}{r['sent']:>8}{r['delivered_pct']:>9.2f}{r['superseded']:>9}"
              f"{r['lost']:>6}{r['stale']:>6}{r['p50_ms']:>9.1f}{r['p90_ms']:>9.1f}{r['p99_ms']:>9.1f}"
              f"{r['max_ms']:>9.1f}{r['gcs_cpu_pct']:>7.1f}")  # fmt: skip
    measured = [r for r in results.values() if "p99_ms" in r]
    passed = bool(measured) and all(
        r["p99_ms"] is not None
        and r["p99_ms"] <= TARGET_P99_MS
        and r["lost"] == r["stale"] == r["subscribers_cut_off"] == 0
        for r in measured
    )
    print(
        f"target p99 ≤ {TARGET_P99_MS:g} ms, none lost or stale: {'met' if passed else 'NOT met'}"
    )
    print(json.dumps({"benchmark": "fanout", "agents": plan.agents, "rate_hz": plan.rate_hz,
                      "subscribers": plan.subscribers, "seconds": plan.seconds, "frame_hz": plan.frame_hz,
                      "load_average": round(load, 2), "target_p99_ms": TARGET_P99_MS, "target_met": passed,
                      "results": results}))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
