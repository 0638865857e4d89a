"""Commands: sent once with their id, closed by the result, timed out, resent after a reconnect."""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable
from typing import Any

from skydrop_contracts.enums import AgentState, CommandAction
from skydrop_contracts.link import AssignDelivery, Command, CommandResult, GcsAck, Hello
from tests.support.gcs import Gcs
from tests.support.gcs_client import expect, sample_points

from .conftest import started_delivery, token_for
from .peers import FakeAgent


async def command_status(gcs: Gcs, delivery_id: int, command_id: str) -> dict[str, Any]:
    found = expect(await gcs.viewer.get(f"/api/deliveries/{delivery_id}"), 200)
    return next(c for c in found["commands"] if c["command_id"] == command_id)


async def issue(gcs: Gcs, delivery_id: int, action: str) -> str:
    body = expect(
        await gcs.operator.post(f"/api/deliveries/{delivery_id}/commands", json={"action": action}),
        202,
    )
    assert body["status"] == "pending"
    return str(body["command_id"])


async def eventually(check: Callable[[], Awaitable[bool]], timeout_s: float = 15.0) -> None:
    """Poll the REST API until ``check`` holds (the GCS offers no event to wait on here)."""
    async with asyncio.timeout(timeout_s):
        while True:
            if await check():
                return
            await asyncio.sleep(0.05)


async def test_start_offline_fails_at_once_and_replans(gcs: Gcs, base_url: str) -> None:
    vehicle_id, _ = await token_for(gcs)
    delivery = await gcs.create_delivery(vehicle_id=vehicle_id)
    started = expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    assert started["command"]["status"] == "failed"
    assert "offline" in started["command"]["result_message"]
    assert started["delivery"]["status"] == "planned"
    found = expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}"), 200)
    assert found["status"] == "planned" and found["started_at"] is None
    assert found["commands"][0]["status"] == "failed"


async def test_start_sends_the_assignment_then_the_command(gcs: Gcs, base_url: str) -> None:
    vehicle_id, token = await token_for(gcs)
    parcel = await gcs.create_parcel(weight_kg=2.25)
    delivery = await gcs.create_delivery(vehicle_id=vehicle_id, parcel_id=parcel["id"])
    agent = await FakeAgent.connect(base_url, token)
    started = expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    assignment = await agent.expect(AssignDelivery)
    command = await agent.expect(Command)
    assert [(p.lat, p.lon, p.alt_amsl) for p in assignment.points] == [
        (p["lat"], p["lon"], p["alt_amsl"]) for p in sample_points()
    ]
    assert (assignment.parcel.parcel_id, assignment.parcel.weight_kg) == (parcel["id"], 2.25)
    assert assignment.landing.model_dump() == delivery["landing"]
    assert (command.command_id, command.action, command.delivery_id) == (
        started["command"]["command_id"], CommandAction.START, delivery["id"],
    )  # fmt: skip
    result = CommandResult(
        command_id=command.command_id, ok=True, state=AgentState.READY, message="started"
    )
    await agent.send(result)
    await agent.expect(GcsAck, lambda ack: ack.ref_id == result.id)
    closed = await command_status(gcs, delivery["id"], command.command_id)
    assert (closed["status"], closed["result_message"]) == ("succeeded", "started")
    assert closed["answered_at"] is not None
    await agent.close()


async def test_results_timeouts_and_late_results(gcs: Gcs, base_url: str) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    did = delivery["id"]
    hold_id = await issue(gcs, did, "hold")
    hold = await agent.expect(Command, lambda c: c.command_id == hold_id)
    assert hold.action is CommandAction.HOLD
    await agent.send(
        CommandResult(command_id=hold_id, ok=False, message="not airborne", state=AgentState.READY)
    )
    await eventually(lambda: _status_is(gcs, did, hold_id, "failed"))

    land_id = await issue(gcs, did, "land")
    await agent.expect(Command, lambda c: c.command_id == land_id)
    # No answer: after command_timeout_s (1 s here) the sweeper times it out.
    await eventually(lambda: _status_is(gcs, did, land_id, "timed_out"))
    late = CommandResult(command_id=land_id, ok=True, state=AgentState.EMERGENCY_LANDING)
    await agent.send(late)
    await agent.expect(GcsAck, lambda ack: ack.ref_id == late.id)
    closed = await command_status(gcs, did, land_id)
    assert closed["status"] == "succeeded"
    assert "past the 1 s timeout" in closed["result_message"]
    await agent.close()


async def _status_is(gcs: Gcs, delivery_id: int, command_id: str, status: str) -> bool:
    return (await command_status(gcs, delivery_id, command_id))["status"] == status


async def test_unanswered_start_times_out_and_replans(gcs: Gcs, base_url: str) -> None:
    vehicle_id, token = await token_for(gcs)
    delivery = await gcs.create_delivery(vehicle_id=vehicle_id)
    agent = await FakeAgent.connect(base_url, token)
    expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    await agent.expect(Command)

    async def replanned() -> bool:
        found = expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}"), 200)
        return bool(found["status"] == "planned" and found["commands"][0]["status"] == "timed_out")

    await eventually(replanned)
    await agent.close()


async def test_sent_once_per_connection_and_again_after_reconnect(
    make_served: Callable[..., Awaitable[tuple[Gcs, str]]],
) -> None:
    gcs, base_url = await make_served(command_timeout_s=8.0)
    agent, delivery = await started_delivery(gcs, base_url)
    hold_id = await issue(gcs, delivery["id"], "hold")
    await agent.expect(Command, lambda c: c.command_id == hold_id)
    await asyncio.sleep(2.5)  # two sweeps: the pending hold is not sent again on this connection
    assert not agent.received(Command)
    await agent.close()

    hello = Hello(
        protocol_version=1, agent_version="fake-1", state=AgentState.HOLD,
        delivery_id=delivery["id"], applied_command_ids=[hold_id],
    )  # fmt: skip
    again = await FakeAgent.connect(base_url, agent.token, hello)
    resent = await again.expect(Command, lambda c: c.command_id == hold_id)
    assert resent.action is CommandAction.HOLD
    assert not again.received(AssignDelivery)  # the agent holds its delivery already
    # The agent answers a known id from its own record; the GCS closes the command.
    await again.send(
        CommandResult(command_id=hold_id, ok=True, state=AgentState.HOLD, message="applied earlier")
    )
    await eventually(lambda: _status_is(gcs, delivery["id"], hold_id, "succeeded"))
    await again.close()


async def test_a_result_for_another_vehicles_command_is_refused(gcs: Gcs, base_url: str) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    hold_id = await issue(gcs, delivery["id"], "hold")
    _, other_token = await token_for(gcs)
    intruder = await FakeAgent.connect(base_url, other_token)
    forged = CommandResult(command_id=hold_id, ok=True, state=AgentState.HOLD)
    await intruder.send(forged)
    await intruder.expect(GcsAck, lambda ack: ack.ref_id == forged.id)  # refused for good, so acked
    assert (await command_status(gcs, delivery["id"], hold_id))["status"] == "pending"
    await intruder.close()
    await agent.close()
