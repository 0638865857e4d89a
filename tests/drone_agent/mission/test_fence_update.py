"""A fence the GCS changed in flight (``update_fence``), on the kinematic vehicle: uploaded at
once and kept as the delivery's (breaches name it, a restart keeps it); a failed upload, another
delivery's fence and the fence already held change nothing and crash nothing."""

from __future__ import annotations

import asyncio
import dataclasses

from drone_agent.mission.controller import Controller
from drone_agent.vehicle.base import FlightMode
from skydrop_contracts.enums import AgentState as S
from skydrop_contracts.enums import EventKind as K
from skydrop_contracts.link import FencePoint, FenceZone, UpdateFence

from ..conftest import Flight
from .test_controller import fly_to

CRANE = FenceZone(
    name="crane", inclusion=False, center=FencePoint(lat=36.3900, lon=127.3700), radius_m=20.0
)


async def _update(flight: Flight, message: UpdateFence) -> None:
    async with asyncio.timeout(10):
        await flight.controller.submit(message)


async def test_a_fence_sent_in_flight_is_uploaded_and_kept_as_the_deliverys(
    flight: Flight,
) -> None:
    await fly_to(flight, S.ENROUTE)
    await _update(flight, UpdateFence(delivery_id=7, fence=[CRANE], revision=1))
    assert flight.vehicle.fence == [CRANE] and flight.vehicle.gf_action == 2
    [updated] = await flight.bodies(K.FENCE_UPDATED)
    assert updated["fence_zones"] == 1 and updated["zones"] == ["crane"]
    assert updated["revision"] == 1 and updated["not_loaded"] == []
    assert flight.controller.state is S.ENROUTE  # the flight goes on

    # An agent restarted now holds the same fence: the mission state carries it.
    ctx = dataclasses.replace(flight.ctx, delivery=None)
    restarted = Controller(ctx, flight.outbox, lambda *_: asyncio.sleep(0))
    await restarted.load()
    assert restarted.ctx.delivery is not None
    assert restarted.ctx.delivery.assignment.fence == [CRANE]

    flight.vehicle.report_breach(FlightMode.HOLD)
    await flight.wait_state(S.HOLD)
    [breach] = await flight.bodies(K.GEOFENCE_BREACH)
    assert breach["zones"] == ["crane"]  # the breach names the new zone


async def test_a_failed_upload_is_a_warning_and_the_old_fence_stays(flight: Flight) -> None:
    await fly_to(flight, S.ENROUTE)
    flight.vehicle.refuse.add("upload_fence")
    await _update(flight, UpdateFence(delivery_id=7, fence=[CRANE], revision=1))
    [warning] = await flight.bodies(K.WARNING)
    assert warning["revision"] == 1 and warning["kept_zones"] == 0
    assert flight.ctx.delivery is not None and flight.ctx.delivery.assignment.fence is None
    assert await flight.bodies(K.FENCE_UPDATED) == []
    assert flight.controller.state is S.ENROUTE


async def test_another_deliverys_fence_and_the_one_held_change_nothing(flight: Flight) -> None:
    await _update(flight, UpdateFence(delivery_id=7, fence=[CRANE], revision=1))  # none assigned
    await fly_to(flight, S.ENROUTE)
    await _update(flight, UpdateFence(delivery_id=8, fence=[CRANE], revision=1))
    ignored = [b for b in await flight.bodies(K.WARNING) if "refused_delivery_id" in b]
    assert [b["refused_delivery_id"] for b in ignored] == [7, 8]
    uploads = flight.vehicle.calls.count("upload_fence")
    await _update(flight, UpdateFence(delivery_id=7, fence=[], revision=1))  # as assigned
    assert flight.vehicle.calls.count("upload_fence") == uploads
    assert await flight.bodies(K.FENCE_UPDATED) == []


async def test_a_zone_the_vehicle_is_in_is_named_as_one_px4_does_not_load(
    flight: Flight,
) -> None:
    await fly_to(flight, S.ENROUTE)
    st = flight.vehicle.state()
    assert st.position is not None
    here = FencePoint(lat=st.position.lat, lon=st.position.lon)
    around = FenceZone(name="incident", inclusion=False, center=here, radius_m=200.0)
    await _update(flight, UpdateFence(delivery_id=7, fence=[around, CRANE], revision=1))
    [updated] = await flight.bodies(K.FENCE_UPDATED)
    assert updated["not_loaded"] == ["incident"]
    assert any("PX4 does not load incident" in e.message for e in await flight.events())
