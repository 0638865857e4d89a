"""End-to-end fixtures: real ``skydrop-gcs``, ``skydrop-sim`` and ``skydrop-agent`` processes.

The simulator runs ``SKYDROP_E2E_SPEED`` times faster than real time (2.5 by
default) so a delivery takes about a minute. At 5, on a 2-core CPU without AVX-512, the
vision landings were starved (a frame's detection takes 30 ms there, 150 ms of the vehicle's
time) and came down over a metre off the pad in one e2e file run of four. Every agent has the
simulator's camera and lands by vision with the product's default landing
settings (the parcel is dropped within 0.5 m of the marker). ``SKYDROP_E2E_AUTOPILOT``
points the full-delivery test at an external autopilot instead (see
README.md, "Agent"): ``SKYDROP_E2E_AUTOPILOT_HOME=lat,lon,alt_amsl`` is then
its home (default: PX4 SIH's own, 47.397742,8.545594,489.4); the operator commands and the
single-vehicle resilience scenarios run against it as well, observing it through its GCS link
(``SKYDROP_E2E_AUTOPILOT_GCS_PORT``).
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import os
from collections.abc import AsyncIterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest
from pymavlink import mavutil

from skydrop_contracts.geo import GeoPoint, LocalProjection
from tests.support.system import Agent, Autopilot, GcsProcess, System, Vehicle, default_route
from tests.support.tcp_proxy import TcpProxy

SPEED = float(os.environ.get("SKYDROP_E2E_SPEED", "2.5"))
EXTERNAL = os.environ.get("SKYDROP_E2E_AUTOPILOT")
#: Wall-clock budget of one delivery at the default speed (generous: 2 shared cores).
FLIGHT_TIMEOUT_S = 420.0 if EXTERNAL else 150.0


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Every scenario here is e2e and slow (a conftest's ``pytestmark`` would mark nothing); an
    external autopilot flies in real time, so its scenarios outlast the suite's 300 s limit."""
    here = Path(__file__).parent
    for item in items:
        if here in item.path.parents:
            item.add_marker(pytest.mark.e2e)
            item.add_marker(pytest.mark.slow)
            if EXTERNAL:
                item.add_marker(pytest.mark.timeout(3 * FLIGHT_TIMEOUT_S))


@dataclass
class Drone:
    vehicle: Vehicle
    autopilot: Autopilot
    agent: Agent
    #: Its delivery: the demo's route on the simulator; on an external autopilot a flat route
    #: from where the vehicle stands (an earlier scenario may have landed it elsewhere).
    route: list[GeoPoint]

    @property
    def processes(self) -> list[Any]:
        return [p for p in (self.autopilot.process, self.agent.process) if p is not None]


@pytest.fixture
async def system(tmp_path: Path) -> AsyncIterator[System]:
    async with System(tmp_path, speed=SPEED) as s:
        yield s


@pytest.fixture
async def gcs(system: System) -> GcsProcess:
    return await system.start_gcs()


async def launch(
    system: System,
    gcs: GcsProcess,
    name: str,
    *,
    proxy: TcpProxy | None = None,
    home: GeoPoint | None = None,
    sim_args: Sequence[str] = (),
    external_ok: bool = False,
    world: Path | None = None,
    camera: str | None = "auto",
    **agent_settings: str,
) -> Drone:
    """A registered vehicle, its autopilot (sim, or the external one) and its agent, online.

    ``external_ok``: the scenario can fly the external autopilot when there is one
    (``SKYDROP_E2E_AUTOPILOT``); ``world`` is then what its camera sees (default: pads on the
    ends of the drone's ``route``, see ``external_world``). ``camera``: the agent's, as
    ``System.start_agent`` takes it (None: none, so it lands by position).
    """
    if external_ok and EXTERNAL:
        camera_world = world or system.root / "external_world.toml"
        autopilot = await system.start_autopilot(world=camera_world)
        home = await where_it_stands(autopilot)
        route = flat_route(home)
        if world is None:
            write_external_world(camera_world, route)
    else:
        args = list(sim_args)
        if home is not None:
            args += ["--home", f"{home.lat},{home.lon}"]
        autopilot = await system.start_sim(name, extra=args)
        route = default_route()
    vehicle = await gcs.api.add_vehicle(name, home)
    link_url = (
        gcs.agent_link_url if proxy is None else f"ws://127.0.0.1:{proxy.port}/api/agent/link"
    )
    # mypy cannot tell that the string settings never fill start_agent's state_dir (a Path).
    agent = await system.start_agent(vehicle, autopilot, link_url, camera=camera, **agent_settings)  # type: ignore[arg-type]
    await gcs.api.wait_vehicle_online(vehicle.id)
    return Drone(vehicle, autopilot, agent, route)


@contextlib.asynccontextmanager
async def pilot_link(drone: Drone) -> AsyncIterator[Any]:
    """A second MAVLink client on the autopilot's GCS link (a pilot, a second GCS). On an
    external autopilot the observer holds that link: the pilot sends there."""
    observer = drone.autopilot.observer
    if observer is not None:
        # Only the observer's thread receives on its link: once it has seen a heartbeat, the
        # connection knows its target.
        await asyncio.to_thread(observer.view)
        yield observer.connection
        return
    assert drone.autopilot.gcs_port is not None
    pilot = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{drone.autopilot.gcs_port}", source_system=250, source_component=190
    )
    try:
        await asyncio.to_thread(pilot.wait_heartbeat, timeout=10)
        yield pilot
    finally:
        pilot.close()


def external_home() -> GeoPoint:
    """The external autopilot's home at boot: the origin of its local frame."""
    raw = os.environ.get("SKYDROP_E2E_AUTOPILOT_HOME", "47.397742,8.545594,489.4")
    lat, lon, alt = (float(v) for v in raw.split(","))
    return GeoPoint(lat=lat, lon=lon, alt_amsl=alt)


async def where_it_stands(autopilot: Autopilot) -> GeoPoint:
    """Where an external autopilot's vehicle stands now, on the flat ground of its boot home.

    Scenarios run one after another on one PX4, and one that lands away from its start (a
    "land now") leaves the vehicle there: the next delivery starts where it stands.
    """
    home = external_home()
    north, east, _ = (await truth(autopilot))["position_ned_m"]
    lat, lon = LocalProjection.at(home).reproject(north, east)
    return GeoPoint(lat=lat, lon=lon, alt_amsl=home.alt_amsl)


def write_external_world(path: Path, route: Sequence[GeoPoint]) -> None:
    """For an external autopilot: flat ground at its home with H pads on dp_1 and dp_n.

    PX4 SIH has no camera; the agent renders this world from the pose PX4 reports
    (``render://``), so the vision landing runs against PX4 as it does on the simulator.
    """
    home, dest = route[0], route[-1]
    path.write_text(
        f"[origin]\nlat = {home.lat}\nlon = {home.lon}\nground_alt_amsl = {home.alt_amsl}\n\n"
        f'[[markers]]\nname = "home"\nlat = {home.lat}\nlon = {home.lon}\n'
        'heading_deg = 0.0\nsize_m = 1.5\ndesign = "h_circle"\n\n'
        f'[[markers]]\nname = "destination"\nlat = {dest.lat}\nlon = {dest.lon}\n'
        'heading_deg = 30.0\nsize_m = 1.5\ndesign = "h_square"\n'
    )


def flat_route(home: GeoPoint) -> list[GeoPoint]:
    """For an external autopilot without our world: out 80 m over a waypoint, land on the ground."""
    proj = LocalProjection.at(home)

    def at(n: float, e: float, up: float) -> GeoPoint:
        lat, lon = proj.reproject(n, e)
        return GeoPoint(lat=lat, lon=lon, alt_amsl=home.alt_amsl + up)

    return [home, at(40, 20, 25), at(70, 50, 0)]


async def truth(autopilot: Autopilot) -> dict[str, Any]:
    """The simulator's ground truth (true position, mode, touchdowns, releases).

    An external autopilot has none: there it is what the autopilot reports of itself (position,
    velocity, time, on the ground; ``MavlinkObserver``).
    """
    if autopilot.observer is not None:
        return autopilot.observer.view()
    assert autopilot.truth_port is not None, "ground truth needs the simulator"
    async with httpx.AsyncClient(timeout=5) as c:
        r = await c.get(f"http://127.0.0.1:{autopilot.truth_port}/truth")
        r.raise_for_status()
        return r.json()


async def nav_state_reached(drone: Drone, nav_state: str, within_s: float = 5.0) -> dict[str, Any]:
    """The truth once the autopilot is in ``nav_state`` (on an external autopilot's GCS link the
    heartbeat that carries it comes at 1 Hz)."""
    deadline = asyncio.get_running_loop().time() + within_s
    while (t := await truth(drone.autopilot))["nav_state"] != nav_state:
        assert asyncio.get_running_loop().time() < deadline, f"not {nav_state}: {t}"
        await asyncio.sleep(0.1)
    return t


def states(delivery: dict[str, Any]) -> list[str]:
    return [e["body"]["to"] for e in delivery["events"] if e["kind"] == "state_changed"]


def kinds(delivery: dict[str, Any]) -> list[str]:
    return [e["kind"] for e in delivery["events"]]


def assert_events_once_and_complete(delivery: dict[str, Any]) -> None:
    """Every event of the delivery stored exactly once, none missing (seq has no gap)."""
    seqs = sorted(e["seq"] for e in delivery["events"])
    ids = [e["event_id"] for e in delivery["events"]]
    assert len(ids) == len(set(ids)), "an event stored twice"
    assert len(seqs) == len(set(seqs)), "a seq stored twice"
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), f"events missing: {seqs}"


def horizontal(a: list[float], b: list[float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


async def settled_drift_m(drone: Drone, sim_seconds: float, settle_s: float = 1.0) -> float:
    """Wait until the vehicle has braked (below 0.3 m/s for ``settle_s`` of sim time: PX4
    overshoots its stop point braking from speed and flies back to it, seen on SITL), then the
    largest drift from that point over ``sim_seconds`` of sim time."""
    slow_since: float | None = None
    while True:
        t = await truth(drone.autopilot)
        if math.hypot(*t["velocity_ned_m_s"][:2]) >= 0.3:
            slow_since = None
        elif slow_since is None:
            slow_since = t["time_s"]
        elif t["time_s"] - slow_since >= settle_s:
            break
        await asyncio.sleep(0.05)
    start, t0, drift = t["position_ned_m"], t["time_s"], 0.0
    while t["time_s"] - t0 < sim_seconds:
        await asyncio.sleep(0.05)
        t = await truth(drone.autopilot)
        assert not t["on_ground"]
        drift = max(drift, horizontal(t["position_ned_m"], start))
    return drift


def story(delivery: dict[str, Any]) -> str:
    """The delivery's whole event list, for assertion messages: a failure late in a flight
    often starts early in it (a roof landing that ended by position, say)."""
    return "\n".join(
        f"{e['seq']} {e['kind']} [{e['agent_state']}] {e['message']}" for e in delivery["events"]
    )
