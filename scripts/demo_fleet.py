"""The fleet of ``make demo``: its vehicles (simulators and agents through
``scripts.fleet``, the launcher the end-to-end tests use too) and what dispatch needs
(destination pads, queued parcels). ``scripts/demo.py`` composes it."""

from __future__ import annotations

import asyncio
import os
import socket
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from sqlalchemy.ext.asyncio import AsyncSession

from drone_agent.sim.world import DEFAULT_WORLD_PATH, World
from gcs_server.config import Settings
from gcs_server.models import Pad
from gcs_server.schemas.dispatch import PadCreate
from gcs_server.schemas.parcels import ParcelCreate
from gcs_server.services import dispatching, parcels
from gcs_server.services.audit import SYSTEM
from skydrop_contracts.geo import GeoPoint, LocalProjection
from skydrop_contracts.link import AGENT_LINK_PATH

from .fleet import PX4_AGENT_PORT, PX4_API_PORT, Process, agent_argv, camera_url, sim_argv

#: More simulated vehicles than this would not fly in real time on a laptop (cameras on).
MAX_VEHICLES = 8
CAMERA_FPS = 15  # the agent detects the newest frame only; more frames would only cost CPU
SIM_READY_TIMEOUT_S = 60.0
#: Destination pads for dispatch besides the world's roof marker, (north, east) m from its
#: origin: on open ground, without markers (landed by position), clear of the home pads' row.
GROUND_PADS = {
    "North field": (160.0, -60.0),
    "West lot": (60.0, -220.0),
    "South yard": (-110.0, -30.0),
}
ROOF_PAD = "Hand-over roof"
#: Home pads of a fleet in the simulated world: a row westwards from its origin pad, away
#: from the hand-over building to the north-east; 60 m apart, beyond twice the default
#: deconfliction buffer (25 m), so that neighbours may take off at the same time.
FLEET_PAD_SPACING_M = 60.0


def fleet_homes(origin: GeoPoint, count: int) -> list[GeoPoint]:
    """``count`` distinct home pads on the world's ground: the origin pad first, then westwards."""
    projection = LocalProjection.at(origin)
    homes = []
    for index in range(count):
        lat, lon = projection.reproject(0.0, -FLEET_PAD_SPACING_M * index)
        homes.append(GeoPoint(lat=lat, lon=lon, alt_amsl=origin.alt_amsl))
    return homes


def demo_pads(world: World) -> list[PadCreate]:
    """The roof marker and the ground pads, as dispatch's destination pads."""
    pads = [PadCreate(name=ROOF_PAD, position=world.marker_geo("destination"), has_marker=True)]
    for name, (north, east) in GROUND_PADS.items():
        lat, lon = world.projection.reproject(north, east)
        position = GeoPoint(lat=lat, lon=lon, alt_amsl=world.ground_alt_amsl)
        pads.append(PadCreate(name=name, position=position, has_marker=False))
    return pads


async def seed_dispatch(session: AsyncSession, settings: Settings, queue_parcels: bool) -> None:
    """The destination pads (once) and, for a fleet, a queued parcel for each pad unless
    parcels are queued already: ``/api/dispatch/plan`` has work at once."""
    known: dict[str, Pad] = {pad.name: pad for pad in await dispatching.list_pads(session)}
    for new in demo_pads(World.load(DEFAULT_WORLD_PATH)):
        if new.name not in known:
            known[new.name] = await dispatching.create_pad(session, SYSTEM, new)
    if not queue_parcels or await dispatching.queue(session):
        return
    for pad in known.values():
        await parcels.create_parcel(
            session,
            settings,
            SYSTEM,
            ParcelCreate(
                description=f"demo parcel for {pad.name}",
                weight_kg=1.5,
                recipient_name="Hand-over facility",
                recipient_phone="+82 42 000 0000",
                recipient_address=pad.name,
                destination_pad_id=pad.id,
            ),
        )


def vehicle_name(index: int) -> str:
    return f"sim-{index + 1}"


def udp_port_is_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        try:
            sock.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True


def fleet_world(settings: Settings, homes: Sequence[GeoPoint]) -> Path:
    """The simulated world with an H marker on every home pad (the default world has one on
    the first): each vehicle lands by vision on its own pad too."""
    if len(homes) == 1:
        return DEFAULT_WORLD_PATH
    markers = "".join(
        f'\n[[markers]]\nname = "home-{vehicle_name(i)}"\nlat = {home.lat}\nlon = {home.lon}\n'
        'heading_deg = 0.0\nsize_m = 1.5\ndesign = "h_circle"\n'
        for i, home in enumerate(homes)
        if i > 0
    )
    path = settings.data_dir / "fleet-world.toml"
    path.write_text(DEFAULT_WORLD_PATH.read_text() + markers)
    return path


def start_vehicles(
    settings: Settings,
    homes: Sequence[GeoPoint],
    tokens: Sequence[str],
    url: str,
    say: Callable[[str], None],
) -> list[Process]:
    """Each simulated vehicle and its agent, wired as PX4 SITL instance i and its mission computer."""
    for index in range(len(homes)):
        if not udp_port_is_free(PX4_AGENT_PORT + index):
            raise SystemExit(
                f"[demo] UDP port {PX4_AGENT_PORT + index} is in use (a PX4 SITL or another "
                "simulator?); stop it first"
            )
    logs = settings.data_dir / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    world = fleet_world(settings, homes)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    sims = []
    for index, home in enumerate(homes):
        argv = sim_argv(
            world,
            api_port=PX4_API_PORT + index,
            agent_port=PX4_AGENT_PORT + index,
            gcs_ports=None,
            instance=index,
            home=home,
            camera_fps=CAMERA_FPS,
        )
        sims.append(Process(vehicle_name(index), argv, logs / f"{vehicle_name(index)}.log", env))
    processes = list(sims)
    for sim in sims:
        sim.start()
    ws_url = url.replace("http://", "ws://", 1) + AGENT_LINK_PATH
    for index, (sim, token) in enumerate(zip(sims, tokens, strict=True)):
        ready = wait_sim_ready(sim)
        state_dir = settings.data_dir / ("agent" if index == 0 else f"agent-{sim.name}")
        argv = agent_argv(
            f"udpin://0.0.0.0:{PX4_AGENT_PORT + index}",
            ws_url,
            state_dir,
            camera_url(ready["camera_port"]),
        )
        agent_env = {**env, "SKYDROP_AGENT_TOKEN": token}
        agent = Process(f"agent-{sim.name}", argv, logs / f"agent-{sim.name}.log", agent_env)
        agent.start()
        processes.append(agent)
        say(f"simulated drone {sim.name!r} and its agent started (agent state: {state_dir})")
    return processes


def wait_sim_ready(sim: Process) -> dict[str, Any]:
    deadline = time.monotonic() + SIM_READY_TIMEOUT_S
    while (ready := sim.ready()) is None:
        sim.check_alive()
        if time.monotonic() > deadline:
            raise SystemExit(f"[demo] {sim.name} did not start; its log: {sim.log_path}")
        time.sleep(0.1)
    return ready


async def stop_vehicles(processes: Sequence[Process]) -> None:
    await asyncio.gather(*(p.stop() for p in reversed(processes)))
