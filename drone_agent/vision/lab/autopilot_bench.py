"""Vision landings against a running autopilot over MAVLink: PX4 SITL, a real PX4, or skydrop-sim.

    python -m drone_agent.vision.lab.landing_bench --autopilot udpin://0.0.0.0:14540 --runs 20

Where ``landing_bench`` alone closes the loop in-process (lock-step physics, no
MAVLink), this flies the agent itself: its MAVSDK adapter, its mission
controller and phases, its offboard velocity stream, its camera rendered
(``render://``) from the pose the autopilot reports, on the autopilot's own
clock and control loops. Each delivery is two landings: the destination pad
70 m out and the home pad at the autopilot's home (both H pads, laid in a flat
world at that home). Figures per landing: the touchdown's distance from the
pad in the autopilot's frame (the camera is rendered in that frame, so this is
the landing's error as the vehicle flies it; PX4's SIH has no GPS wander, so
its frame is the truth), the miss the lander measured itself, the method
(vision or position) and the detection counts. The last line is JSON.

An autopilot to compare with gets matched settings: flat ground, no wind, a
receiver that does not wander, real time (``skydrop-sim --world
drone_agent/sim/worlds/flat.toml --gps-noise 0 --gps-drift 0``): on the default
world the simulator's forward lidar sees the hand-over building on this route.
"""

from __future__ import annotations

import asyncio
import math
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import structlog
from pydantic import SecretStr

from drone_agent.config import AgentSettings
from drone_agent.main import build_vision_landing
from drone_agent.mission.context import MissionContext
from drone_agent.mission.controller import Controller
from drone_agent.outbox import Outbox
from drone_agent.vehicle.mavsdk import MavsdkVehicle
from drone_agent.vision.lab.progress import Progress, cpu_name
from skydrop_contracts.enums import AgentState, CommandAction, EventKind
from skydrop_contracts.geo import GeoPoint, LocalProjection, distance_m
from skydrop_contracts.link import AssignDelivery, Command, LandingSettings, ParcelInfo

log = structlog.get_logger(__name__)

PAD_SIZE_M = 1.5
#: The destination pad and the waypoint on the way, north/east of home (m), and the cruise height.
DESTINATION_NE_M = (70.0, 50.0)
WAYPOINT_NE_M = (40.0, 20.0)
CRUISE_M = 25.0
DELIVERY_TIMEOUT_S = 900.0
MAX_FAILED_DELIVERIES = 3
END_STATES = frozenset({AgentState.COMPLETED, AgentState.ABORTED, AgentState.FAILED})


@dataclass(frozen=True)
class Landing:
    delivery: int
    point: str  # destination | home
    method: str  # vision | position
    error_m: float | None  # touchdown to the pad, in the autopilot's frame
    measured_m: float | None  # the miss the lander measured (the marker's offset at touchdown)
    frames_detected: int | None


def route_at(home: GeoPoint) -> list[GeoPoint]:
    proj = LocalProjection.at(home)

    def at(n: float, e: float, up: float) -> GeoPoint:
        lat, lon = proj.reproject(n, e)
        return GeoPoint(lat=lat, lon=lon, alt_amsl=home.alt_amsl + up)

    return [home, at(*WAYPOINT_NE_M, CRUISE_M), at(*DESTINATION_NE_M, 0.0)]


def world_toml(route: Sequence[GeoPoint]) -> str:
    """Flat ground at the autopilot's home, an H pad there and one on dp_n."""
    home, dest = route[0], route[-1]
    return (
        f"[origin]\nlat = {home.lat}\nlon = {home.lon}\nground_alt_amsl = {home.alt_amsl}\n\n"
        f'[[markers]]\nname = "home"\nlat = {home.lat}\nlon = {home.lon}\n'
        f'heading_deg = 0.0\nsize_m = {PAD_SIZE_M}\ndesign = "h_circle"\n\n'
        f'[[markers]]\nname = "destination"\nlat = {dest.lat}\nlon = {dest.lon}\n'
        f'heading_deg = 30.0\nsize_m = {PAD_SIZE_M}\ndesign = "h_square"\n'
    )


class _Recorder:
    """The controller's event sink: what a GCS would store, kept in order."""

    def __init__(self) -> None:
        self.events: list[tuple[EventKind, AgentState, int | None, dict[str, Any]]] = []

    async def __call__(
        self,
        kind: EventKind,
        state: AgentState,
        delivery_id: int | None,
        message: str,
        body: dict[str, Any],
    ) -> None:
        self.events.append((kind, state, delivery_id, {"message": message, **body}))
        log.info("event", kind=kind.value, state=state.value, message=message)

    def of(self, delivery_id: int) -> list[tuple[EventKind, AgentState, dict[str, Any]]]:
        return [(k, s, b) for k, s, d, b in self.events if d == delivery_id]


def landings_of(
    delivery_id: int,
    events: list[tuple[EventKind, AgentState, dict[str, Any]]],
    pads: dict[str, GeoPoint],
) -> list[Landing]:
    """Each landing of a delivery: the destination's (its landing_result, then the landed
    event) and the home pad's (the landed event in HOME_LANDING; vision when the lander
    looked for the marker there)."""
    out: list[Landing] = []
    result: dict[str, Any] | None = None
    home_vision = False
    for kind, state, body in events:
        if kind is EventKind.LANDING_RESULT:
            result = body
        elif kind is EventKind.LANDING_DECISION and state is AgentState.HOME_LANDING:
            home_vision = home_vision or body.get("decision") == "acquire"
        elif kind is EventKind.LANDED and state is not AgentState.RETURN_HOME:
            point = "home" if state is AgentState.HOME_LANDING else "destination"
            where = (
                GeoPoint(lat=body["lat_deg"], lon=body["lon_deg"], alt_amsl=body["alt_amsl_m"])
                if body.get("lat_deg") is not None
                else None
            )
            if point == "home":
                method = "vision" if home_vision else "position"
                frames = None
            else:
                method = str((result or {}).get("method", "position"))
                frames = (result or {}).get("frames_detected")
            out.append(
                Landing(
                    delivery=delivery_id,
                    point=point,
                    method=method,
                    error_m=distance_m(where, pads[point]) if where is not None else None,
                    measured_m=body.get("target_error_m"),
                    frames_detected=frames,
                )
            )
            result = None
    return out


async def _until(predicate: Any, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise TimeoutError(f"{what}: not within {timeout_s:.0f} s")
        await asyncio.sleep(0.2)


async def fly(url: str, runs: int, overrides: dict[str, Any], progress: Progress) -> list[Landing]:
    vehicle = MavsdkVehicle(url)
    connected = await vehicle.connect()
    if not connected.ok:
        raise RuntimeError(f"autopilot {url}: {connected.message}")
    with tempfile.TemporaryDirectory(prefix="skydrop-autopilot-bench-") as tmp:
        try:
            await _until(
                lambda: vehicle.state().home is not None and vehicle.state().position is not None,
                60.0,
                "the autopilot's home and position",
            )
            home = vehicle.state().home
            assert home is not None
            route = route_at(home)
            world = Path(tmp) / "world.toml"
            world.write_text(world_toml(route))
            settings = AgentSettings(
                autopilot_url=url,
                token=SecretStr("bench"),
                camera_source=f"render://{world}",
                state_dir=Path(tmp),
                **overrides,
            )
            return await _deliveries(settings, vehicle, route, runs, progress)
        finally:
            await vehicle.close()


async def _deliveries(
    settings: AgentSettings,
    vehicle: MavsdkVehicle,
    route: list[GeoPoint],
    runs: int,
    progress: Progress,
) -> list[Landing]:
    vision = build_vision_landing(settings, vehicle)
    outbox = await Outbox.open(settings.state_dir / "agent.sqlite3")
    recorder = _Recorder()

    async def no_snapshot(reason: str) -> str | None:
        return None

    ctx = MissionContext(
        vehicle=vehicle,
        settings=settings,
        gcs_link_down_s=lambda: None,
        take_snapshot=no_snapshot,
        vision=vision,
    )
    controller = Controller(ctx, outbox, recorder)
    task = asyncio.create_task(controller.run())
    pads = {"home": route[0], "destination": route[-1]}
    landings: list[Landing] = []
    try:
        delivery_id = failures = 0
        while len(landings) < runs:
            delivery_id += 1
            await controller.submit(
                AssignDelivery(
                    delivery_id=delivery_id,
                    points=route,
                    parcel=ParcelInfo(parcel_id=delivery_id, tracking_code="BENCH", weight_kg=1.0),
                    landing=LandingSettings(marker_size_m=PAD_SIZE_M),
                )
            )
            await _until(
                lambda: controller.state in {AgentState.READY, *END_STATES}, 120.0, "ready"
            )
            if controller.state is not AgentState.READY:
                raise RuntimeError(f"delivery {delivery_id} not ready: {recorder.of(delivery_id)}")
            await controller.submit(
                Command(
                    command_id=f"bench-{delivery_id}",
                    delivery_id=delivery_id,
                    action=CommandAction.START,
                )
            )
            await _until(lambda: controller.state in END_STATES, DELIVERY_TIMEOUT_S, "the delivery")
            got = landings_of(delivery_id, recorder.of(delivery_id), pads)
            # A delivery that lands nowhere (refused start, fault) would be retried at once, for
            # ever: a few in a row say the autopilot is not fit to fly, not that a landing missed.
            failures = 0 if got else failures + 1
            if failures >= MAX_FAILED_DELIVERIES:
                raise RuntimeError(
                    f"{failures} deliveries in a row landed nowhere; the last: "
                    f"{[b.get('message') for _, _, b in recorder.of(delivery_id)][-5:]}"
                )
            for landing in got[: runs - len(landings)]:
                landings.append(landing)
                progress.update(1, error_m=math.nan if landing.error_m is None else landing.error_m)
    finally:
        task.cancel()
        await asyncio.gather(task, return_exceptions=True)
        if vision is not None:
            await vision.close()
        await outbox.close()
    return landings


def summarize(landings: list[Landing]) -> dict[str, Any]:
    errors = np.array([x.error_m for x in landings if x.error_m is not None])
    on_pad = sum(1 for x in landings if x.error_m is not None and x.error_m <= PAD_SIZE_M / 2)
    return {
        "runs": len(landings),
        "by_vision": sum(1 for x in landings if x.method == "vision"),
        "on_pad": on_pad,
        "mean_m": round(float(errors.mean()), 3) if errors.size else None,
        "p95_m": round(float(np.percentile(errors, 95)), 3) if errors.size else None,
        "max_m": round(float(errors.max()), 3) if errors.size else None,
    }


def report(url: str, landings: list[Landing]) -> dict[str, Any]:
    print(
        f"\n{'#':>3} {'delivery':>8} {'point':<12} {'method':<9} {'error m':>8} {'measured m':>10}"
    )
    for i, x in enumerate(landings, 1):
        err = "-" if x.error_m is None else f"{x.error_m:.3f}"
        meas = "-" if x.measured_m is None else f"{x.measured_m:.3f}"
        print(f"{i:>3} {x.delivery:>8} {x.point:<12} {x.method:<9} {err:>8} {meas:>10}")
    summary = {
        "autopilot": url,
        "cpu": cpu_name(),
        **summarize(landings),
    }
    print(
        f"\n{summary['runs']} landings, {summary['by_vision']} by vision, {summary['on_pad']} on the pad; "
        f"touchdown mean {summary['mean_m']} m, p95 {summary['p95_m']} m, max {summary['max_m']} m"
    )
    return summary


def run(url: str, runs: int, overrides: dict[str, Any]) -> dict[str, Any]:
    """Fly ``runs`` landings on the autopilot at ``url``; print the table; the summary."""
    t0 = time.monotonic()
    with Progress(runs, "landings") as progress:
        landings = asyncio.run(fly(url, runs, overrides, progress))
    return {**report(url, landings), "wall_s": round(time.monotonic() - t0, 1)}
