"""``make demo``: run Skydrop locally on a SQLite file in ./data.

Idempotent: re-running keeps the database and the admin account. The admin's
password is generated and printed once when the account is created; set
SKYDROP_ADMIN_PASSWORD to choose it (a re-run with it set resets the password).
Each step is a small function so later steps slot in before ``wait``.

After the GCS: the simulated drones (``skydrop-sim``, ``--vehicles N``, one by
default) and their agents (``skydrop-agent``, landing by vision on their
cameras), started by ``scripts.fleet`` as the end-to-end tests start theirs.
Vehicle ``sim-i`` is PX4 SITL instance i - 1 (API link 14580+i-1 → 14540+i-1),
registered at its own home pad (``demo_fleet.fleet_homes``: ``sim-1`` on the
simulated world's home pad, the others in a row westwards, each with an H
marker), its agent's state in data/agent (``sim-1``) or data/agent-sim-i, the
logs in data/logs. The destination pads for dispatch are registered, and with
a fleet a parcel queued for each; unless one is already waiting, ``sim-1``
gets a registered parcel with a planned delivery whose route ends on the
rooftop H marker of ``drone_agent/sim/worlds/default.toml``: open the UI and
press *start*.
"""

from __future__ import annotations

import argparse
import asyncio
import secrets
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import httpx
from sqlalchemy.ext.asyncio import AsyncSession

from drone_agent.sim.world import DEFAULT_WORLD_PATH, World
from gcs_server import migrate
from gcs_server.config import Settings
from gcs_server.db import create_engine_for, session_factory
from gcs_server.models import ZoneKind
from gcs_server.schemas.parcels import ParcelCreate
from gcs_server.schemas.users import UserCreate
from gcs_server.schemas.vehicles import VehicleCreate
from gcs_server.schemas.zones import LatLon, PolygonGeometry, ZoneIn
from gcs_server.security import PasswordHasher
from gcs_server.services import deliveries, parcels, users, vehicles, zones
from gcs_server.services.audit import SYSTEM
from gcs_server.services.deliveries import DeliveryFilter
from skydrop_contracts.enums import DeliveryStatus, Role
from skydrop_contracts.geo import GeoPoint, LocalProjection
from skydrop_contracts.link import LandingSettings

from .demo_fleet import (
    MAX_VEHICLES,
    fleet_homes,
    seed_dispatch,
    start_vehicles,
    stop_vehicles,
    vehicle_name,
)
from .fleet import Process

ADMIN = "admin"
GCS_COMMAND = Path(sys.executable).with_name("skydrop-gcs")
DEMO_VEHICLE = "sim-1"


def example_route(
    world_path: Path = DEFAULT_WORLD_PATH, cruise_alt_m: float = 30.0
) -> list[GeoPoint]:
    """Home pad → a waypoint at cruise height beside the straight line → the roof marker (dp_n on the H)."""
    world = World.load(world_path)
    home = world.origin
    marker = world.marker_geo("destination")
    proj = LocalProjection.at(home)
    north, east = proj.project(marker.lat, marker.lon)
    lat, lon = proj.reproject(north * 0.5, east * 0.5 - 20.0)
    return [home, GeoPoint(lat=lat, lon=lon, alt_amsl=home.alt_amsl + cruise_alt_m), marker]


def say(message: str) -> None:
    print(f"[demo] {message}", flush=True)


def prepare_data(settings: Settings) -> None:
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    say(f"data folder: {settings.data_dir.resolve()}  database: {settings.database_url}")


def upgrade_database(settings: Settings) -> None:
    migrate.upgrade(settings.database_url)
    say(f"database schema at revision {migrate.head_revision()}")


async def _ensure_admin(settings: Settings) -> str | None:
    """Create the admin (or reset its password to SKYDROP_ADMIN_PASSWORD); the new password, if any."""
    engine = create_engine_for(settings.database_url)
    passwords = PasswordHasher(settings)
    try:
        async with session_factory(engine)() as session:
            existing = await users.find_by_username(session, ADMIN)
            if existing is None:
                password = settings.admin_password or secrets.token_urlsafe(12)
                await users.create_user(
                    session,
                    passwords,
                    SYSTEM,
                    UserCreate(username=ADMIN, password=password, role=Role.ADMIN),
                )
                return password
            if settings.admin_password and not passwords.verify(
                existing.password_hash, settings.admin_password
            ):
                await users.set_password(
                    session, passwords, SYSTEM, existing, settings.admin_password
                )
                return settings.admin_password
            return None
    finally:
        await engine.dispose()


def ensure_admin(settings: Settings) -> None:
    password = asyncio.run(_ensure_admin(settings))
    if password is None:
        say(f"admin account {ADMIN!r} exists; its password was printed when it was made "
            "(set SKYDROP_ADMIN_PASSWORD and re-run to reset it)")  # fmt: skip
    elif settings.admin_password:
        say(f"admin account {ADMIN!r} has the password from SKYDROP_ADMIN_PASSWORD")
    else:
        say(f"admin account created: user {ADMIN!r}, password {password}  (shown only now)")


def port_is_free(host: str, port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        return sock.connect_ex((host if host != "0.0.0.0" else "127.0.0.1", port)) != 0


def start_gcs(settings: Settings) -> subprocess.Popen[bytes]:
    if not port_is_free(settings.host, settings.port):
        raise SystemExit(
            f"[demo] port {settings.port} is in use; choose another with SKYDROP_PORT=…"
        )
    return subprocess.Popen(
        [str(GCS_COMMAND), "serve", "--host", settings.host, "--port", str(settings.port)]
    )


def gcs_url(settings: Settings) -> str:
    host = "127.0.0.1" if settings.host in ("0.0.0.0", "") else settings.host
    return f"http://{host}:{settings.port}"


def wait_healthy(url: str, process: subprocess.Popen[bytes], timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise SystemExit(f"[demo] the GCS exited with code {process.returncode}")
        try:
            if httpx.get(f"{url}/api/health", timeout=1.0).status_code == 200:
                return
        except httpx.TransportError:
            pass
        time.sleep(0.2)
    raise SystemExit(f"[demo] the GCS did not answer at {url} within {timeout_s:.0f} s")


async def _seed_obstacles(session: AsyncSession, settings: Settings, world: World) -> None:
    """The world's buildings as known obstacles (from the ground to the roof), once."""
    known = {z.name for z in await zones.all_zones(session) if z.kind is ZoneKind.OBSTACLE}
    new = []
    for building in world.buildings:
        if building.name in known:
            continue
        corners = [world.projection.reproject(n, e) for n, e in building.corners()]
        obstacle = ZoneIn(
            name=building.name,
            kind=ZoneKind.OBSTACLE,
            reason="building in the simulated world",
            geometry=PolygonGeometry(vertices=[LatLon(lat=lat, lon=lon) for lat, lon in corners]),
            floor_amsl_m=world.ground_alt_amsl,
            ceiling_amsl_m=building.roof_alt_amsl,
        )
        new.append(zones.checked(obstacle, settings))
    if new:
        await zones.create_zones(session, SYSTEM, new, source="demo")


async def _register(
    session: AsyncSession, settings: Settings, name: str, home: GeoPoint
) -> tuple[int, str]:
    """The vehicle's id and a fresh agent token (tokens are stored hashed: one per run)."""
    known, _ = await vehicles.list_vehicles(session, 1000, 0)
    vehicle = next((v for v in known if v.name == name), None)
    if vehicle is None:
        vehicle, token = await vehicles.register_vehicle(
            session,
            settings,
            SYSTEM,
            VehicleCreate(name=name, description="simulated (make demo)", home=home),
        )
    else:
        vehicle, token = await vehicles.rotate_token(session, SYSTEM, vehicle.id)
    return vehicle.id, token


async def _seed(settings: Settings, homes: Sequence[GeoPoint]) -> tuple[list[str], int | None]:
    """The demo vehicles' tokens, the dispatch pads, and sim-1's ready delivery (if new)."""
    engine = create_engine_for(settings.database_url)
    try:
        async with session_factory(engine)() as session:
            await _seed_obstacles(session, settings, World.load(DEFAULT_WORLD_PATH))
            registered = [
                await _register(session, settings, vehicle_name(i), home)
                for i, home in enumerate(homes)
            ]
            await seed_dispatch(session, settings, queue_parcels=len(homes) > 1)
            vehicle_id = registered[0][0]
            tokens = [token for _, token in registered]
            waiting, _ = await deliveries.list_deliveries(
                session,
                DeliveryFilter(status=[DeliveryStatus.PLANNED], vehicle_id=vehicle_id),
                1,
                0,
            )
            if waiting:
                return tokens, None
            parcel = await parcels.create_parcel(
                session,
                settings,
                SYSTEM,
                ParcelCreate(
                    description="demo parcel",
                    weight_kg=2.0,
                    recipient_name="Hand-over facility",
                    recipient_phone="+82 42 000 0000",
                    recipient_address="Roof pad, hand-over facility",
                ),
            )
            pad = World.load(DEFAULT_WORLD_PATH).marker("destination")
            delivery = await deliveries.create_delivery(
                session,
                settings,
                SYSTEM,
                parcel_id=parcel.id,
                vehicle_id=vehicle_id,
                points=example_route(),
                landing=LandingSettings(marker_size_m=pad.size_m),
            )
            return tokens, delivery.id
    finally:
        await engine.dispose()


def _interrupt(_signum: int, _frame: object) -> None:
    raise KeyboardInterrupt


def run_until_exit(gcs: subprocess.Popen[bytes], vehicles: Sequence[Process]) -> None:
    while gcs.poll() is None and all(p.running for p in vehicles):
        time.sleep(0.5)


def stop(gcs: subprocess.Popen[bytes] | None, vehicles: Sequence[Process]) -> None:
    asyncio.run(stop_vehicles(vehicles))
    if gcs is None or gcs.poll() is not None:
        return
    gcs.terminate()
    try:
        gcs.wait(timeout=10)
    except subprocess.TimeoutExpired:
        gcs.kill()


def vehicle_count(text: str) -> int:
    count = int(text)
    if not 1 <= count <= MAX_VEHICLES:
        raise argparse.ArgumentTypeError(f"from 1 to {MAX_VEHICLES}")
    return count


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m scripts.demo", description=__doc__)
    parser.add_argument(
        "--vehicles",
        type=vehicle_count,
        default=1,
        help=f"simulated vehicles, each with its agent at its own home pad (1 to {MAX_VEHICLES})",
    )
    return parser.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    signal.signal(signal.SIGTERM, _interrupt)
    settings = Settings()
    gcs: subprocess.Popen[bytes] | None = None
    vehicles: list[Process] = []
    try:
        prepare_data(settings)
        upgrade_database(settings)
        ensure_admin(settings)
        gcs = start_gcs(settings)
        url = gcs_url(settings)
        wait_healthy(url, gcs)
        homes = fleet_homes(World.load(DEFAULT_WORLD_PATH).origin, args.vehicles)
        tokens, delivery_id = asyncio.run(_seed(settings, homes))
        vehicles = start_vehicles(settings, homes, tokens, url, say)
        say(f"logs of the simulators and agents: {settings.data_dir / 'logs'}")
        if delivery_id is not None:
            say(
                f"example delivery {delivery_id} is planned: home pad → roof marker; press start at {url}/#/deliveries/{delivery_id}"
            )
        else:
            say(f"a planned delivery is already waiting for {DEMO_VEHICLE}: press start in the UI")
        if args.vehicles > 1:
            say(
                f"{args.vehicles} vehicles; parcels wait in the dispatch queue: POST "
                f"/api/dispatch/plan, then /api/dispatch/apply ({url}/docs), then start each delivery"
            )
        say(f"Skydrop GCS is running: {url}  (API docs: {url}/docs)  — Ctrl-C stops it")
        run_until_exit(gcs, vehicles)
    except KeyboardInterrupt:
        say("stopping")
    finally:
        stop(gcs, vehicles)
    return 0


if __name__ == "__main__":
    sys.exit(main())
