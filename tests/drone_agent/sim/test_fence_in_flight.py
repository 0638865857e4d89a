"""A fence the GCS changed in flight, from the agent's controller over MAVSDK to ``skydrop-sim``
on UDP: uploaded while the delivery flies, loaded at once as PX4 does (an area around the
vehicle is left out with PX4's text), and the new keep-out zone ahead breached at its edge."""

from __future__ import annotations

import asyncio
import contextlib
import time
from pathlib import Path
from typing import Any

from drone_agent.config import AgentSettings
from drone_agent.mission.context import MissionContext
from drone_agent.mission.controller import Controller
from drone_agent.outbox import Outbox
from drone_agent.sim.world import World
from drone_agent.vehicle.mavsdk import MavsdkVehicle
from skydrop_contracts.enums import AgentState, CommandAction, EventKind
from skydrop_contracts.geo import GeoPoint, LocalProjection
from skydrop_contracts.link import (
    AssignDelivery,
    Command,
    FencePoint,
    FenceZone,
    ParcelInfo,
    UpdateFence,
)
from tests.drone_agent.sim.conftest import sim_process

HOME = World.load().origin
PROJ = LocalProjection.at(HOME)


def at(north_m: float, east_m: float = 0.0, up_m: float = 0.0) -> GeoPoint:
    lat, lon = PROJ.reproject(north_m, east_m)
    return GeoPoint(lat=lat, lon=lon, alt_amsl=HOME.alt_amsl + up_m)


def circle(name: str, north_m: float, radius_m: float) -> FenceZone:
    centre = at(north_m)
    return FenceZone(
        name=name,
        inclusion=False,
        center=FencePoint(lat=centre.lat, lon=centre.lon),
        radius_m=radius_m,
    )


async def _until(what: str, check: Any, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not check():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        await asyncio.sleep(0.05)


async def test_a_keep_out_zone_sent_in_flight_reaches_the_autopilot_and_is_breached(
    tmp_path: Path,
) -> None:
    events: list[tuple[EventKind, AgentState, str, dict[str, Any]]] = []

    async def sink(
        kind: EventKind, state: AgentState, _delivery: int | None, message: str, body: Any
    ) -> None:
        events.append((kind, state, message, body))

    def bodies(kind: EventKind) -> list[dict[str, Any]]:
        return [body for k, _, _, body in events if k is kind]

    settings = AgentSettings.model_validate({"flight": {"takeoff_height_m": 10.0}})
    with sim_process() as sim:
        vehicle = MavsdkVehicle(sim.api_url)
        assert (await vehicle.connect()).ok
        outbox = await Outbox.open(tmp_path / "agent.sqlite3")
        ctx = MissionContext(
            vehicle=vehicle,
            settings=settings,
            gcs_link_down_s=lambda: None,
            take_snapshot=lambda _reason: asyncio.sleep(0, None),
        )
        controller = Controller(ctx, outbox, sink)
        task = asyncio.create_task(controller.run())
        try:
            route = [HOME, at(100.0, up_m=10.0), at(200.0)]
            parcel = ParcelInfo(parcel_id=1, tracking_code="SKY-1", weight_kg=1.0)
            await controller.submit(AssignDelivery(delivery_id=1, points=route, parcel=parcel))
            await _until("ready", lambda: controller.state is AgentState.READY)
            start = Command(command_id="start", delivery_id=1, action=CommandAction.START)
            assert (result := await controller.submit(start)) is not None and result.ok
            await _until("enroute", lambda: controller.state is AgentState.ENROUTE)
            assert sim.truth()["geofence"]["areas"] == 0

            # A police incident around the vehicle, and a crane 40 m ahead (30..50 m north).
            incident, crane = circle("incident", 0.0, 25.0), circle("crane", 40.0, 10.0)
            await controller.submit(UpdateFence(delivery_id=1, fence=[incident, crane], revision=1))
            [updated] = bodies(EventKind.FENCE_UPDATED)
            assert updated["fence_zones"] == 2 and updated["not_loaded"] == ["incident"]
            assert sim.truth()["geofence"]["areas"] == 1  # PX4 left the incident's area out
            texts = [m.text for m in sim.gcs.of_type("STATUSTEXT")]
            assert any(t.startswith("Geofence invalid, doesn't contain current") for t in texts)

            await _until("the breach", lambda: bodies(EventKind.GEOFENCE_BREACH), 60.0)
            [breach] = sim.truth()["geofence"]["breaches"]
            assert breach["what"] == "exclusion" and breach["action"] == 2
            assert 28.0 < PROJ.project(breach["lat"], breach["lon"])[0] < 32.0  # at its edge
            assert bodies(EventKind.GEOFENCE_BREACH)[0]["zones"] == ["crane"]
            await _until("the hold", lambda: controller.state is AgentState.HOLD)
        finally:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task
            await vehicle.close()
            await outbox.close()
