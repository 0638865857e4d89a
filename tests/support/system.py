"""Real Skydrop processes for end-to-end tests: a GCS, simulated drones, their agents.

One ``System`` owns a temp folder and every process it starts (each in its
own process group, logs in the folder, stopped on exit, killed if it will
not stop). Ports are free loopback ports; nothing touches a fixed port::

    async with System(tmp_path) as system:          # database="postgres" for PostgreSQL
        gcs = await system.start_gcs()              # uvicorn, migrated DB, an admin logged in
        api = gcs.api                               # GcsClient (tests/support/gcs_client.py)
        vehicle = await api.add_vehicle("drone-1")  # registered at the sim world's home pad
        sim = await system.start_sim()              # skydrop-sim, MAVLink on a free UDP port
        agent = await system.start_agent(vehicle, sim, gcs.agent_link_url)
        await api.wait_vehicle_online(vehicle.id)
        delivery = await api.plan_delivery(vehicle.id)   # parcel + route ending on the roof marker
        await api.start_delivery(delivery["id"])

``SKYDROP_E2E_AUTOPILOT`` (e.g. ``udpin://0.0.0.0:14540``) makes
``start_autopilot`` hand back that external autopilot (a PX4 SITL the user
started) instead of a simulator. The UI's Playwright tests reuse this
harness: ``gcs.url`` is the browser's address, ``gcs.admin_password`` logs in.

``System`` composes the helpers beside it: ``processes`` (child processes and waiting on
them), ``gcs_process`` (the GCS process, whose ``api`` is the ``GcsClient`` of
``gcs_client``: every REST call the tests make), ``mavlink`` (an external autopilot's own
view of itself).
"""

from __future__ import annotations

import asyncio
import os
import secrets
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, Literal
from uuid import uuid4

from drone_agent.sim.world import DEFAULT_WORLD_PATH
from scripts.fleet import agent_argv, camera_url, child_env, sim_argv

from .gcs_client import Vehicle, default_route
from .gcs_process import ADMIN, GcsProcess
from .mavlink import MavlinkObserver
from .processes import Process, run_once, wait_until
from .services import free_port, postgres_url, service_missing, tcp_reachable

#: The simulator's camera rate in the tests, frames per wall-clock second.
CAMERA_FPS = 10.0


@dataclass
class Autopilot:
    """A MAVLink autopilot the agent can reach: a simulator process, or an external one."""

    agent_url: str  # what the agent's MAVSDK connects with
    process: Process | None = None  # None for an external autopilot
    gcs_port: int | None = (
        None  # where the sim's GCS link sends: a second MAVLink client listens here
    )
    truth_port: int | None = None  # the sim's HTTP truth endpoint (true pose, marker positions)
    camera_port: int | None = None  # the sim's MJPEG camera stream
    camera_world: Path | None = None  # an external autopilot's world, rendered from its pose
    #: An external autopilot's own view of itself, from its GCS link (no ground truth there).
    observer: MavlinkObserver | None = None

    @property
    def camera_url(self) -> str | None:
        if self.camera_port is not None:
            return camera_url(self.camera_port)
        if self.camera_world is not None:
            return f"render://{self.camera_world}?fps={CAMERA_FPS:g}"
        return None


@dataclass
class Agent:
    process: Process
    state_dir: Path
    vehicle: Vehicle


#: What the end-to-end tests take from here: ``System`` and what it starts and hands back.
__all__ = [
    "Agent",
    "Autopilot",
    "GcsProcess",
    "System",
    "Vehicle",
    "default_route",
    "wait_until",
]


class System:
    """Starts and owns every process of one end-to-end scenario."""

    def __init__(
        self, root: Path, database: Literal["sqlite", "postgres"] = "sqlite", speed: float = 1.0
    ) -> None:
        self.root = root
        self.database = database
        self.speed = speed
        self.processes: list[Process] = []
        self._pg_db: str | None = None
        self._gcs: list[GcsProcess] = []
        self._observers: list[MavlinkObserver] = []

    async def __aenter__(self) -> System:
        self.root.mkdir(parents=True, exist_ok=True)
        return self

    async def __aexit__(
        self, et: type[BaseException] | None, e: BaseException | None, tb: TracebackType | None
    ) -> None:
        await self.close()

    async def close(self) -> None:
        for gcs in self._gcs:
            await gcs.close()
        for observer in self._observers:
            observer.close()
        await asyncio.gather(*(p.stop() for p in reversed(self.processes)), return_exceptions=True)
        if self._pg_db is not None:
            await asyncio.to_thread(_drop_postgres_db, self._pg_db)

    def _env(self, **extra: str) -> dict[str, str]:
        return child_env(**extra)

    def _spawn(self, name: str, argv: list[str], env: dict[str, str]) -> Process:
        process = Process(name, argv, self.root / f"{name}.log", env)
        process.start()
        self.processes.append(process)
        return process

    # ----------------------------------------------------------------- GCS

    async def _database_url(self) -> str:
        if self.database == "sqlite":
            return f"sqlite:///{self.root / 'gcs.sqlite3'}"
        if not tcp_reachable("127.0.0.1", 5432):
            service_missing("PostgreSQL is not running on 127.0.0.1:5432")
        self._pg_db = f"skydrop_e2e_{uuid4().hex[:10]}"
        await asyncio.to_thread(_create_postgres_db, self._pg_db)
        return postgres_url().rsplit("/", 1)[0] + f"/{self._pg_db}"

    async def start_gcs(self, **settings: str) -> GcsProcess:
        """Migrate a fresh database, create the admin, serve on a free port, log in."""
        db_url = await self._database_url()
        port = free_port()
        password = secrets.token_urlsafe(12)
        env = self._env(
            SKYDROP_DATA_DIR=str(self.root / "gcs-data"),
            SKYDROP_DATABASE_URL=db_url,
            SKYDROP_ARGON2_TIME_COST="1",
            SKYDROP_ARGON2_MEMORY_KIB="8192",
            # Tests fly back to back; a turnaround test sets its own.
            **{"SKYDROP_TURNAROUND_S": "0"}
            | {f"SKYDROP_{k.upper()}": v for k, v in settings.items()},
        )
        cli = [sys.executable, "-m", "gcs_server.cli"]
        await run_once([*cli, "db", "upgrade"], env, self.root / "gcs-setup.log")
        await run_once(
            [*cli, "create-user", ADMIN, "--role", "admin"],
            env,
            self.root / "gcs-setup.log",
            stdin=password + "\n",
        )
        process = self._spawn(
            "gcs", [*cli, "serve", "--host", "127.0.0.1", "--port", str(port)], env
        )
        gcs = GcsProcess(process=process, port=port, database_url=db_url, admin_password=password)
        self._gcs.append(gcs)
        await gcs.wait_ready()
        await gcs.login()
        return gcs

    # ----------------------------------------------------------------- autopilots

    async def start_autopilot(
        self, name: str = "sim", *, world: Path = DEFAULT_WORLD_PATH, extra: Sequence[str] = ()
    ) -> Autopilot:
        """``SKYDROP_E2E_AUTOPILOT`` if set (an external PX4 SITL), else a fresh ``skydrop-sim``.

        For the external autopilot ``world`` is what its camera sees (PX4 SIH has none: the
        agent renders it from the reported pose), so it must lie at that autopilot's home.
        """
        external = os.environ.get("SKYDROP_E2E_AUTOPILOT")
        if external:
            observer = MavlinkObserver(
                int(os.environ.get("SKYDROP_E2E_AUTOPILOT_GCS_PORT", "14550"))
            )
            self._observers.append(observer)
            return Autopilot(agent_url=external, camera_world=world, observer=observer)
        return await self.start_sim(name, world=world, extra=extra)

    async def start_sim(
        self, name: str = "sim", *, world: Path = DEFAULT_WORLD_PATH, extra: Sequence[str] = ()
    ) -> Autopilot:
        """``skydrop-sim`` with its API link to a free agent port and its GCS link to another (for pymavlink).

        Its camera streams at ``CAMERA_FPS`` (wall clock) while someone watches: at the
        speed factor the sim runs, rendering, encoding and detecting 30 frames a second per
        vehicle would take more than a 2-core machine has, and the agent only ever
        detects the newest frame anyway.
        """
        agent_port = free_port(_UDP)
        gcs_port = free_port(_UDP)
        argv = sim_argv(
            world,
            api_port=free_port(_UDP),
            agent_port=agent_port,
            gcs_ports=(free_port(_UDP), gcs_port),
            speed=self.speed,
            camera_fps=CAMERA_FPS,
            extra=extra,
        )
        process = self._spawn(name, argv, self._env())
        ready: dict[str, Any] = {}

        async def is_ready() -> bool:
            ready.update(process.ready() or {})
            return bool(ready)

        await wait_until(f"{name} to report ready", is_ready, 30.0, [process])
        return Autopilot(
            agent_url=f"udpin://127.0.0.1:{agent_port}",
            process=process,
            gcs_port=gcs_port,
            truth_port=ready.get("truth_port"),
            camera_port=ready.get("camera_port"),
        )

    # ----------------------------------------------------------------- agents

    async def start_agent(
        self,
        vehicle: Vehicle,
        autopilot: Autopilot,
        gcs_url: str,
        *,
        name: str | None = None,
        state_dir: Path | None = None,
        camera: str | None = "auto",
        **settings: str,
    ) -> Agent:
        """``skydrop-agent`` for ``vehicle`` on ``autopilot``; ``settings`` become ``SKYDROP_AGENT_*``.

        ``camera``: ``"auto"`` is the simulator's MJPEG stream (or, for an external
        autopilot, frames rendered from its reported pose in ``camera_world``), None none.
        """
        name = name or f"agent-{vehicle.name}"
        if camera == "auto":
            camera = autopilot.camera_url
        # The landing's 20 Hz of setpoints is per second of the vehicle's time, which the sim speeds up.
        settings.setdefault("landing__setpoint_rate_hz", f"{min(100.0, 20.0 * self.speed):g}")
        if detector := os.environ.get("SKYDROP_E2E_DETECTOR"):  # default: the agent's (ssd)
            settings.setdefault("vision__detector", detector)
        state_dir = state_dir or self.root / name
        env = self._env(
            SKYDROP_AGENT_TOKEN=vehicle.token,
            **{f"SKYDROP_AGENT_{k.upper()}": v for k, v in settings.items()},
        )
        argv = agent_argv(autopilot.agent_url, gcs_url, state_dir, camera)
        return Agent(process=self._spawn(name, argv, env), state_dir=state_dir, vehicle=vehicle)

    async def restart_agent(self, agent: Agent, crash: bool = True) -> None:
        """Kill (``crash``) or stop the agent, and start it again on the same state folder."""
        await (agent.process.kill() if crash else agent.process.stop())
        agent.process.start()


_UDP = 2  # socket.SOCK_DGRAM


def _create_postgres_db(name: str) -> None:
    import psycopg

    with psycopg.connect(postgres_url(), autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{name}"')


def _drop_postgres_db(name: str) -> None:
    import psycopg

    with psycopg.connect(postgres_url(), autocommit=True) as conn:
        conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
