"""Real Skydrop processes for end-to-end tests: a GCS, simulated drones, their agents.

One ``System`` owns a temp folder and every process it starts (each in its
own process group, logs in the folder, stopped on exit, killed if it will
not stop). Ports are free loopback ports; nothing touches a fixed port::

    async with System(tmp_path) as system:          # database="postgres" for PostgreSQL
        gcs = await system.start_gcs()              # uvicorn, migrated DB, an admin logged in
        api = gcs.api                               # httpx.AsyncClient with the admin's token
        vehicle = await gcs.add_vehicle("drone-1")  # registered at the sim world's home pad
        sim = await system.start_sim()              # skydrop-sim, MAVLink on a free UDP port
        agent = await system.start_agent(vehicle, sim)
        await gcs.wait_vehicle_online(vehicle.id)
        delivery = await gcs.plan_delivery(vehicle.id)   # parcel + route ending on the roof marker
        await gcs.start(delivery["id"])

``SKYDROP_E2E_AUTOPILOT`` (e.g. ``udpin://0.0.0.0:14540``) makes
``start_autopilot`` hand back that external autopilot (a PX4 SITL the user
started) instead of a simulator. The UI's Playwright tests reuse this
harness: ``gcs.url`` is the browser's address, ``gcs.admin_password`` logs in.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import secrets
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any, Literal
from uuid import uuid4

import httpx
from pymavlink import mavutil

from drone_agent.sim.autopilot.modes import NavState
from drone_agent.sim.world import DEFAULT_WORLD_PATH, World
from scripts.demo import example_route
from skydrop_contracts.geo import GeoPoint
from skydrop_contracts.link import AGENT_LINK_PATH

from .services import free_port, postgres_url, service_missing, tcp_reachable

REPO_ROOT = Path(__file__).resolve().parents[2]
ADMIN = "admin"
STOP_TIMEOUT_S = 8.0
#: The simulator's camera rate in the tests, frames per wall-clock second.
CAMERA_FPS = 10.0


class ProcessFailed(RuntimeError):
    pass


@dataclass
class Process:
    """One child process; its output goes to ``log_path``."""

    name: str
    argv: list[str]
    log_path: Path
    env: dict[str, str]
    popen: subprocess.Popen[bytes] | None = None

    def start(self) -> None:
        log = self.log_path.open("ab")
        log.write(f"\n--- start {' '.join(self.argv)}\n".encode())
        log.flush()
        self.popen = subprocess.Popen(
            self.argv,
            cwd=REPO_ROOT,
            env=self.env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        log.close()

    @property
    def running(self) -> bool:
        return self.popen is not None and self.popen.poll() is None

    def check_alive(self) -> None:
        if self.popen is not None and self.popen.poll() is not None:
            raise ProcessFailed(
                f"{self.name} exited with {self.popen.returncode}; log:\n{self.tail()}"
            )

    def tail(self, lines: int = 60) -> str:
        try:
            return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-lines:])
        except OSError:
            return ""

    async def stop(self, sig: int = signal.SIGTERM) -> None:
        """Signal the process group, wait, kill it if it will not go."""
        p = self.popen
        if p is None or p.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(p.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            await asyncio.to_thread(p.wait, STOP_TIMEOUT_S)
        if p.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, signal.SIGKILL)
            await asyncio.to_thread(p.wait)

    async def kill(self) -> None:
        """Die at once, as a crash does (no clean shutdown)."""
        await self.stop(signal.SIGKILL)


async def wait_until(
    what: str,
    check: Callable[[], Awaitable[bool]],
    timeout_s: float,
    processes: Sequence[Process] = (),
    interval_s: float = 0.1,
) -> None:
    """Poll ``check`` until true; fail early (with its log) if one of ``processes`` dies."""
    deadline = time.monotonic() + timeout_s
    while True:
        for p in processes:
            p.check_alive()
        if await check():
            return
        if time.monotonic() > deadline:
            logs = "\n".join(f"--- {p.name}:\n{p.tail()}" for p in processes)
            raise TimeoutError(f"timed out after {timeout_s:.0f} s waiting for {what}\n{logs}")
        await asyncio.sleep(interval_s)


@dataclass
class Vehicle:
    id: int
    name: str
    token: str
    home: GeoPoint


@dataclass
class Gcs:
    """A running GCS (``skydrop-gcs serve``) with an admin session."""

    process: Process
    port: int
    database_url: str
    admin_password: str
    api: httpx.AsyncClient = field(init=False)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    @property
    def agent_link_url(self) -> str:
        return f"ws://127.0.0.1:{self.port}{AGENT_LINK_PATH}"

    async def wait_ready(self, timeout_s: float = 60.0) -> None:
        async def healthy() -> bool:
            try:
                async with httpx.AsyncClient(base_url=self.url, timeout=2.0) as c:
                    return (await c.get("/api/health")).status_code == 200
            except httpx.HTTPError:
                return False

        await wait_until("the GCS to answer /api/health", healthy, timeout_s, [self.process])

    async def login(self) -> None:
        async with httpx.AsyncClient(base_url=self.url, timeout=10.0) as c:
            r = await c.post(
                "/api/auth/login", json={"username": ADMIN, "password": self.admin_password}
            )
            r.raise_for_status()
            token = r.json()["access_token"]
        self.api = httpx.AsyncClient(
            base_url=self.url, timeout=15.0, headers={"Authorization": f"Bearer {token}"}
        )

    async def restart(self, downtime_s: float = 0.0) -> None:
        """Stop the server, optionally stay down, start it again on the same port and database."""
        await self.process.stop()
        await asyncio.sleep(downtime_s)
        self.process.start()
        await self.wait_ready()

    # ----------------------------------------------------------------- REST helpers

    async def call(self, method: str, path: str, **kwargs: Any) -> Any:
        r = await self.api.request(method, path, **kwargs)
        if r.status_code >= 400:
            raise AssertionError(f"{method} {path} → {r.status_code}: {r.text}")
        return r.json() if r.content else None

    async def add_vehicle(self, name: str, home: GeoPoint | None = None) -> Vehicle:
        home = home or World.load(DEFAULT_WORLD_PATH).origin
        body = await self.call(
            "POST", "/api/vehicles", json={"name": name, "home": home.model_dump()}
        )
        return Vehicle(id=body["vehicle"]["id"], name=name, token=body["token"], home=home)

    async def vehicle(self, vehicle_id: int) -> dict[str, Any]:
        return await self.call("GET", f"/api/vehicles/{vehicle_id}")  # type: ignore[no-any-return]

    async def wait_vehicle_online(self, vehicle_id: int, timeout_s: float = 60.0) -> None:
        async def online() -> bool:
            return (await self.vehicle(vehicle_id))["status"] == "online"

        await wait_until(f"vehicle {vehicle_id} online", online, timeout_s, [self.process])

    async def create_parcel(
        self, weight_kg: float = 2.0, recipient: str = "Ada Lovelace"
    ) -> dict[str, Any]:
        return await self.call(  # type: ignore[no-any-return]
            "POST",
            "/api/parcels",
            json={
                "weight_kg": weight_kg,
                "recipient_name": recipient,
                "recipient_phone": "+82 10 1234 5678",
                "recipient_address": "Hand-over facility, roof pad 1",
            },
        )

    async def plan_delivery(
        self,
        vehicle_id: int,
        points: Sequence[GeoPoint] | None = None,
        weight_kg: float = 2.0,
        **landing: Any,
    ) -> dict[str, Any]:
        parcel = await self.create_parcel(weight_kg)
        route = list(points or default_route())
        body: dict[str, Any] = {
            "parcel_id": parcel["id"],
            "vehicle_id": vehicle_id,
            "points": [p.model_dump() for p in route],
        }
        if landing:
            body["landing"] = landing
        return await self.call("POST", "/api/deliveries", json=body)  # type: ignore[no-any-return]

    async def start(self, delivery_id: int) -> dict[str, Any]:
        return await self.call("POST", f"/api/deliveries/{delivery_id}/start")  # type: ignore[no-any-return]

    async def command(self, delivery_id: int, action: str) -> dict[str, Any]:
        return await self.call(  # type: ignore[no-any-return]
            "POST", f"/api/deliveries/{delivery_id}/commands", json={"action": action}
        )

    async def delivery(self, delivery_id: int) -> dict[str, Any]:
        return await self.call("GET", f"/api/deliveries/{delivery_id}")  # type: ignore[no-any-return]

    async def wait_delivery(
        self,
        delivery_id: int,
        predicate: Callable[[dict[str, Any]], bool],
        what: str,
        timeout_s: float,
        processes: Sequence[Process] = (),
    ) -> dict[str, Any]:
        latest: dict[str, Any] = {}

        async def check() -> bool:
            nonlocal latest
            latest = await self.delivery(delivery_id)
            return predicate(latest)

        try:
            await wait_until(what, check, timeout_s, [self.process, *processes], interval_s=0.25)
        except TimeoutError as exc:
            state = latest.get("agent_state"), latest.get("status")
            events = [(e["seq"], e["kind"], e["message"]) for e in latest.get("events", [])][-15:]
            raise TimeoutError(f"{exc}\nlast state {state}\nlast events {events}") from None
        return latest

    async def wait_agent_state(
        self, delivery_id: int, state: str, timeout_s: float, processes: Sequence[Process] = ()
    ) -> dict[str, Any]:
        return await self.wait_delivery(
            delivery_id,
            lambda d: d.get("agent_state") == state,
            f"agent state {state}",
            timeout_s,
            processes,
        )


def default_route(world_path: Path = DEFAULT_WORLD_PATH) -> list[GeoPoint]:
    """The demo's route: home pad → a waypoint at cruise height → the roof marker of the simulated world."""
    return example_route(world_path)


class MavlinkObserver:
    """What an external autopilot reports of itself on its GCS link (PX4 SITL sends it to UDP 14550).

    The tests' stand-in for the simulator's ground truth: ``view()`` has the same keys as the
    sim's ``/truth`` for position, velocity, time, being on the ground and the navigation state,
    in PX4's local frame (NED metres about its EKF origin, the home it booted at).

    A thread reads the link all the time: read only when looked at, the socket's buffer fills
    up while a test waits, the kernel drops what comes after, and the view is seconds old.
    """

    def __init__(self, port: int) -> None:
        #: Also a second MAVLink client of the autopilot (a pilot's GCS) for the tests to send
        #: from; only the observer's thread receives on it.
        self.connection = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=251)
        self._latest: dict[str, Any] = {}
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._reader = threading.Thread(target=self._read, name="mavlink-observer", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        while not self._closed.is_set():
            try:
                msg = self.connection.recv_match(blocking=True, timeout=0.2)
            except OSError:
                return  # closed under us
            if msg is None:
                continue
            kind = msg.get_type()
            if kind == "HEARTBEAT" and msg.get_srcComponent() != 1:
                continue  # the autopilot's heartbeat, not another component's
            with self._lock:
                self._latest[kind] = msg

    def view(self) -> dict[str, Any]:
        deadline = time.monotonic() + 5.0  # the landed state and heartbeat come at 1 Hz
        while True:
            with self._lock:
                pos = self._latest.get("LOCAL_POSITION_NED")
                ext = self._latest.get("EXTENDED_SYS_STATE")
                heartbeat = self._latest.get("HEARTBEAT")
            if pos is not None and ext is not None and heartbeat is not None:
                break
            if time.monotonic() > deadline:
                raise RuntimeError("no position, landed state or heartbeat from the autopilot")
            time.sleep(0.1)
        mode = heartbeat.custom_mode
        main, sub = (mode >> 16) & 0xFF, (mode >> 24) & 0xFF
        return {
            "time_s": pos.time_boot_ms / 1000.0,
            "position_ned_m": [pos.x, pos.y, pos.z],
            "velocity_ned_m_s": [pos.vx, pos.vy, pos.vz],
            "on_ground": ext.landed_state == mavutil.mavlink.MAV_LANDED_STATE_ON_GROUND,
            "nav_state": next(
                (s.name for s in NavState if s.value == (main, sub)), f"{main}.{sub}"
            ),
        }

    def close(self) -> None:
        self._closed.set()
        self._reader.join(timeout=2.0)
        self.connection.close()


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
            return f"http://127.0.0.1:{self.camera_port}/stream.mjpg"
        if self.camera_world is not None:
            return f"render://{self.camera_world}?fps={CAMERA_FPS:g}"
        return None


@dataclass
class Agent:
    process: Process
    state_dir: Path
    vehicle: Vehicle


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
        self._clients: list[httpx.AsyncClient] = []
        self._observers: list[MavlinkObserver] = []

    async def __aenter__(self) -> System:
        self.root.mkdir(parents=True, exist_ok=True)
        return self

    async def __aexit__(
        self, et: type[BaseException] | None, e: BaseException | None, tb: TracebackType | None
    ) -> None:
        await self.close()

    async def close(self) -> None:
        for client in self._clients:
            await client.aclose()
        for observer in self._observers:
            observer.close()
        await asyncio.gather(*(p.stop() for p in reversed(self.processes)), return_exceptions=True)
        if self._pg_db is not None:
            await asyncio.to_thread(_drop_postgres_db, self._pg_db)

    def _env(self, **extra: str) -> dict[str, str]:
        env = {
            k: v
            for k, v in os.environ.items()
            if not k.startswith(("SKYDROP_AGENT_", "SKYDROP_SIM_"))
        }
        env["PYTHONUNBUFFERED"] = "1"
        env.update(extra)
        return env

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

    async def start_gcs(self, **settings: str) -> Gcs:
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
        await _run_once([*cli, "db", "upgrade"], env, self.root / "gcs-setup.log")
        await _run_once(
            [*cli, "create-user", ADMIN, "--role", "admin"],
            env,
            self.root / "gcs-setup.log",
            stdin=password + "\n",
        )
        process = self._spawn(
            "gcs", [*cli, "serve", "--host", "127.0.0.1", "--port", str(port)], env
        )
        gcs = Gcs(process=process, port=port, database_url=db_url, admin_password=password)
        await gcs.wait_ready()
        await gcs.login()
        self._clients.append(gcs.api)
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
        argv = [
            sys.executable,
            "-m",
            "drone_agent.sim.cli",
            "--world",
            str(world),
            "--speed-factor",
            str(self.speed),
            "--api-port",
            str(free_port(_UDP)),
            "--api-remote-port",
            str(agent_port),
            "--gcs-port",
            str(free_port(_UDP)),
            "--gcs-remote-port",
            str(gcs_port),
            "--truth-port",
            "0",
            "--camera-port",
            "0",
            "--camera-fps",
            str(CAMERA_FPS),
            *extra,
        ]
        process = self._spawn(name, argv, self._env())
        ready: dict[str, Any] = {}

        async def is_ready() -> bool:
            for line in process.log_path.read_text(errors="replace").splitlines():
                if line.startswith("{") and '"ready"' in line:
                    ready.update(json.loads(line))
                    return True
            return False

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
        argv = [
            sys.executable,
            "-m",
            "drone_agent.main",
            "--autopilot",
            autopilot.agent_url,
            "--gcs-url",
            gcs_url,
            "--state-dir",
            str(state_dir),
            *(["--camera", camera] if camera else []),
        ]
        return Agent(process=self._spawn(name, argv, env), state_dir=state_dir, vehicle=vehicle)

    async def restart_agent(self, agent: Agent, crash: bool = True) -> None:
        """Kill (``crash``) or stop the agent, and start it again on the same state folder."""
        await (agent.process.kill() if crash else agent.process.stop())
        agent.process.start()


_UDP = 2  # socket.SOCK_DGRAM


async def _run_once(
    argv: list[str], env: dict[str, str], log_path: Path, stdin: str | None = None
) -> None:
    proc = await asyncio.create_subprocess_exec(
        *argv,
        cwd=REPO_ROOT,
        env=env,
        stdin=asyncio.subprocess.PIPE if stdin is not None else asyncio.subprocess.DEVNULL,
        stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.STDOUT,
    )
    out, _ = await proc.communicate(stdin.encode() if stdin is not None else None)
    with log_path.open("ab") as log:
        log.write(out)
    if proc.returncode != 0:
        raise ProcessFailed(
            f"{' '.join(argv)} failed ({proc.returncode}):\n{out.decode(errors='replace')}"
        )


def _create_postgres_db(name: str) -> None:
    import psycopg

    with psycopg.connect(postgres_url(), autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{name}"')


def _drop_postgres_db(name: str) -> None:
    import psycopg

    with psycopg.connect(postgres_url(), autocommit=True) as conn:
        conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
