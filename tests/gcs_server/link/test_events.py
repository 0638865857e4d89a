"""Agent events: stored once per id (across reconnects), acked, and moving the delivery on."""

from __future__ import annotations

from typing import Any

import pytest
from sqlalchemy.exc import OperationalError

from gcs_server.services import agent_events
from skydrop_contracts.enums import AgentState as S
from skydrop_contracts.enums import EventKind as K
from skydrop_contracts.link import Event, GcsAck, LinkError
from tests.support.gcs import Gcs
from tests.support.gcs_client import expect

from .conftest import started_delivery, token_for
from .peers import FakeAgent


async def send_acked(agent: FakeAgent, event: Event) -> None:
    await agent.send(event)
    await agent.expect(GcsAck, lambda ack: ack.ref_id == event.id)


async def detail(gcs: Gcs, delivery_id: int) -> dict[str, Any]:
    return expect(await gcs.viewer.get(f"/api/deliveries/{delivery_id}"), 200)


async def test_full_delivery_moves_delivery_and_parcel(gcs: Gcs, base_url: str) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    did = delivery["id"]
    steps: list[tuple[K, S, dict[str, Any], str | None, str | None]] = [
        # kind, state, body, expected delivery status, expected parcel status
        (K.STATE_CHANGED, S.READY, {}, "starting", "assigned"),
        (K.STATE_CHANGED, S.TAKEOFF, {}, "in_flight", "in_flight"),
        (K.WAYPOINT_REACHED, S.ENROUTE, {"index": 1}, "in_flight", "in_flight"),
        (K.STATE_CHANGED, S.PRECISION_LANDING, {}, "in_flight", "in_flight"),
        (
            K.LANDING_RESULT,
            S.LANDED,
            {"target_error_m": 0.12, "rmse_m": 0.15},
            "in_flight",
            "in_flight",
        ),
        (K.PARCEL_RELEASED, S.RELEASING, {"gripper_ack": True}, "returning", "delivered"),
        (K.STATE_CHANGED, S.RETURNING, {}, "returning", "delivered"),
        (K.STATE_CHANGED, S.COMPLETED, {}, "completed", "delivered"),
    ]
    sent = []
    for kind, state, body, delivery_status, parcel_status in steps:
        event = agent.event(kind, state, did, body=body, message=f"{kind.value} {state.value}")
        await send_acked(agent, event)
        sent.append(event)
        found = await detail(gcs, did)
        assert (found["status"], found["parcel"]["status"]) == (delivery_status, parcel_status), (
            kind
        )
    found = await detail(gcs, did)
    assert [e["event_id"] for e in found["events"]] == [e.id for e in sent]
    assert found["landing_result"] == {"target_error_m": 0.12, "rmse_m": 0.15}
    assert found["landing_error_m"] == 0.12
    assert found["agent_state"] == "completed"
    assert found["ended_at"] is not None
    # A terminal delivery ignores what comes after.
    await send_acked(agent, agent.event(K.STATE_CHANGED, S.FAILED, did))
    assert (await detail(gcs, did))["status"] == "completed"
    await agent.close()


async def test_event_stored_once_across_reconnects(gcs: Gcs, base_url: str) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    did = delivery["id"]
    takeoff = agent.event(K.STATE_CHANGED, S.TAKEOFF, did)
    await send_acked(agent, takeoff)
    await send_acked(agent, takeoff)  # resent on the same connection (ack lost)
    await agent.close()
    vehicle_id = delivery["vehicle_id"]
    again = await FakeAgent.connect(base_url, agent.token)
    await send_acked(again, takeoff)  # resent from the outbox after a reconnect
    enroute = again.event(K.STATE_CHANGED, S.ENROUTE, did)
    await send_acked(again, enroute)
    found = await detail(gcs, did)
    assert [e["event_id"] for e in found["events"]] == [takeoff.id, enroute.id]
    assert found["vehicle_id"] == vehicle_id
    await again.close()


async def test_event_of_another_vehicles_delivery_is_kept_apart(gcs: Gcs, base_url: str) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    _, other_token = await token_for(gcs)
    intruder = await FakeAgent.connect(base_url, other_token)
    await send_acked(intruder, intruder.event(K.STATE_CHANGED, S.ABORTED, delivery["id"]))
    found = await detail(gcs, delivery["id"])
    assert found["status"] == "starting" and found["events"] == []
    await intruder.close()
    await agent.close()


async def test_refused_event_changes_nothing(gcs: Gcs, base_url: str) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    await agent.send_raw(
        '{"type": "event", "id": "e-1", "seq": -1, "kind": "landed", "state": "landed"}'
    )
    error = await agent.expect(LinkError)
    assert (error.code, error.ref_id) == ("bad_message", "e-1")
    assert "seq" in error.message
    # Not acked: the agent resends it, and a GCS that understands it stores it then.
    assert not [ack for ack in agent.received(GcsAck) if ack.ref_id == "e-1"]
    assert (await detail(gcs, delivery["id"]))["events"] == []
    await agent.close()


async def test_a_store_failure_is_not_acked_and_the_resend_is_stored(
    gcs: Gcs, base_url: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    real = agent_events.record_event

    async def database_away(*args: object, **kwargs: object) -> None:
        raise OperationalError("INSERT", {}, Exception("database is locked"))

    monkeypatch.setattr(agent_events, "record_event", database_away)
    takeoff = agent.event(K.STATE_CHANGED, S.TAKEOFF, delivery["id"])
    await agent.send(takeoff)
    error = await agent.expect(LinkError)
    assert (error.code, error.ref_id) == ("internal", takeoff.id)
    assert not [ack for ack in agent.received(GcsAck) if ack.ref_id == takeoff.id]
    monkeypatch.setattr(agent_events, "record_event", real)
    await send_acked(agent, takeoff)  # the agent's resend, over the same link
    found = await detail(gcs, delivery["id"])
    assert [e["event_id"] for e in found["events"]] == [takeoff.id]
    assert found["status"] == "in_flight"
    await agent.close()
