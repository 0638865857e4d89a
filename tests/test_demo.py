"""``make demo`` itself: the GCS, a simulated drone and its agent from one command, twice.

The demo script runs as the README's first command does (its own processes, a SQLite
database in a fresh data folder); the test reads the system through the REST API.
"""

from __future__ import annotations

import asyncio
import itertools
import os
import secrets
import signal
import sys
from pathlib import Path
from typing import Any

import httpx
import pytest

from drone_agent.sim.world import DEFAULT_WORLD_PATH, World
from scripts.demo_fleet import GROUND_PADS, ROOF_PAD
from skydrop_contracts.geo import GeoPoint, distance_m
from tests.support.processes import REPO_ROOT
from tests.support.services import free_port

pytestmark = [pytest.mark.e2e, pytest.mark.slow]


class Demo:
    def __init__(self, data_dir: Path, port: int, password: str) -> None:
        self.env = {
            k: v for k, v in os.environ.items() if not k.startswith("SKYDROP_")
        }  # the demo's own defaults, not this machine's settings
        self.env.update(
            SKYDROP_DATA_DIR=str(data_dir),
            SKYDROP_PORT=str(port),
            SKYDROP_ADMIN_PASSWORD=password,
            PYTHONUNBUFFERED="1",
        )
        self.url = f"http://127.0.0.1:{port}"
        self.password = password
        self.lines: list[str] = []
        self._drains: set[asyncio.Task[None]] = set()  # held: the loop keeps only weak references

    async def run_until(
        self, text: str, *args: str, timeout_s: float = 90.0
    ) -> asyncio.subprocess.Process:
        process = await asyncio.create_subprocess_exec(
            sys.executable,
            "-m",
            "scripts.demo",
            *args,
            cwd=REPO_ROOT,
            env=self.env,
            stdout=asyncio.subprocess.PIPE,
            stderr=asyncio.subprocess.STDOUT,
        )
        assert process.stdout is not None
        try:
            async with asyncio.timeout(timeout_s):
                while True:
                    line = (await process.stdout.readline()).decode(errors="replace")
                    if not line:
                        raise AssertionError(f"the demo ended:\n{''.join(self.lines[-30:])}")
                    self.lines.append(line)
                    if text in line:
                        break
        except BaseException:
            await self.stop(process)
            raise
        drain = asyncio.get_running_loop().create_task(self._drain(process))
        self._drains.add(drain)
        drain.add_done_callback(self._drains.discard)
        return process

    async def _drain(self, process: asyncio.subprocess.Process) -> None:
        assert process.stdout is not None
        while line := await process.stdout.readline():
            self.lines.append(line.decode(errors="replace"))

    async def stop(self, process: asyncio.subprocess.Process) -> int:
        if process.returncode is None:
            process.send_signal(signal.SIGTERM)
        async with asyncio.timeout(30):
            return await process.wait()

    async def api(self) -> httpx.AsyncClient:
        async with httpx.AsyncClient(base_url=self.url, timeout=10.0) as c:
            r = await c.post(
                "/api/auth/login", json={"username": "admin", "password": self.password}
            )
            r.raise_for_status()
        return httpx.AsyncClient(
            base_url=self.url,
            timeout=10.0,
            headers={"Authorization": f"Bearer {r.json()['access_token']}"},
        )


def _geo(point: dict[str, float]) -> GeoPoint:
    return GeoPoint(lat=point["lat"], lon=point["lon"], alt_amsl=point["alt_amsl"])


async def _planned(api: httpx.AsyncClient) -> list[dict[str, Any]]:
    r = await api.get("/api/deliveries", params={"status": "planned"})
    r.raise_for_status()
    return r.json()["items"]


async def test_make_demo_runs_the_system_and_is_idempotent(tmp_path: Path) -> None:
    demo = Demo(tmp_path / "data", free_port(), secrets.token_urlsafe(12))
    world = World.load(DEFAULT_WORLD_PATH)
    pad = world.marker("destination")

    first = await demo.run_until("Skydrop GCS is running")
    try:
        api = await demo.api()
        async with api:
            # The simulated drone's agent comes online on its own.
            async with asyncio.timeout(60):
                while True:
                    [vehicle] = (await api.get("/api/vehicles")).json()["items"]
                    if vehicle["status"] == "online":
                        break
                    await asyncio.sleep(0.5)
            assert vehicle["name"] == "sim-1"
            assert distance_m(world.origin, _geo(vehicle["home"])) < 0.5
            [planned] = await _planned(api)
            detail = (await api.get(f"/api/deliveries/{planned['id']}")).json()
            assert distance_m(_geo(detail["points"][-1]), world.marker_geo("destination")) < 0.1
            assert detail["landing"]["marker_size_m"] == pad.size_m
            # The world's buildings are known obstacles, the roof pad's among them.
            obstacles = (await api.get("/api/zones", params={"kind": "obstacle"})).json()["items"]
            assert [(z["name"], z["ceiling_amsl_m"]) for z in obstacles] == [
                (b.name, b.roof_alt_amsl) for b in world.buildings
            ]
    finally:
        assert await demo.stop(first) == 0, "".join(demo.lines[-30:])

    # Again on the same data folder: the same database, account and waiting delivery.
    second = await demo.run_until("a planned delivery is already waiting")
    try:
        async with await demo.api() as api:
            assert [d["id"] for d in await _planned(api)] == [planned["id"]]
    finally:
        assert await demo.stop(second) == 0, "".join(demo.lines[-30:])


async def test_make_demo_with_a_fleet_registers_every_vehicle_and_the_dispatch_pads(
    tmp_path: Path,
) -> None:
    """``make demo VEHICLES=3``: three simulated vehicles at their own pads, online, and parcels
    queued for the registered pads that dispatch places on the two free ones (sim-1 has the
    example delivery)."""
    demo = Demo(tmp_path / "data", free_port(), secrets.token_urlsafe(12))
    process = await demo.run_until("Skydrop GCS is running", "--vehicles", "3")
    try:
        async with await demo.api() as api:
            async with asyncio.timeout(90):
                while True:
                    fleet = (await api.get("/api/vehicles")).json()["items"]
                    if len(fleet) == 3 and all(v["status"] == "online" for v in fleet):
                        break
                    await asyncio.sleep(0.5)
            assert sorted(v["name"] for v in fleet) == ["sim-1", "sim-2", "sim-3"]
            homes = [_geo(v["home"]) for v in fleet]
            assert min(distance_m(a, b) for a, b in itertools.combinations(homes, 2)) > 50.0
            pads = {p["name"] for p in (await api.get("/api/pads")).json()}
            assert pads == {ROOF_PAD, *GROUND_PADS}
            queue = (await api.get("/api/dispatch/queue")).json()
            assert len(queue) == len(pads)
            plan = (await api.post("/api/dispatch/plan", json={})).json()
            assert sorted(a["vehicle_name"] for a in plan["assignments"]) == ["sim-2", "sim-3"]
            assert len(plan["unplaced"]) == len(pads) - 2, plan
    finally:
        assert await demo.stop(process) == 0, "".join(demo.lines[-30:])
