"""A zone written while a delivery is in flight reaches its vehicle: the new fence over the
agent link (now, or when the agent connects again), and an alarm where the route meets it."""

from __future__ import annotations

from typing import Any

import pytest

from gcs_server.services import fence_updates
from skydrop_contracts.enums import AgentState as S
from skydrop_contracts.enums import EventKind as K
from skydrop_contracts.link import PROTOCOL_VERSION, GcsAck, Hello, UpdateFence
from tests.support.gcs import Gcs
from tests.support.gcs_client import expect

from .conftest import started_delivery
from .peers import FakeAgent

#: Over the first leg of the sample route (home pad → the waypoint 30 m up).
ON_THE_FIRST_LEG = {"lat": 36.38330, "lon": 127.36655}
FAR_AWAY = {"lat": 36.39500, "lon": 127.38000}


def zone(name: str, centre: dict[str, float], **fields: Any) -> dict[str, Any]:
    return {
        "name": name,
        "reason": "police incident",
        "geometry": {"type": "circle", "center": centre, "radius_m": 15.0},
        "floor_amsl_m": 0.0,
        "ceiling_amsl_m": 300.0,
        **fields,
    }


async def _in_flight(agent: FakeAgent, delivery_id: int) -> None:
    """The agent reports the fence uploaded (GF_ACTION 2: hold) and takes off."""
    for kind, state, body in (
        (K.MISSION_UPLOADED, S.READY, {"fence_zones": 0, "gf_action": 2}),
        (K.STATE_CHANGED, S.TAKEOFF, {"from": "ready", "to": "takeoff"}),
        (K.STATE_CHANGED, S.ENROUTE, {"from": "takeoff", "to": "enroute"}),
    ):
        event = agent.event(kind, state, delivery_id, body=body)
        await agent.send(event)
        await agent.expect(GcsAck, lambda a, e=event: a.ref_id == e.id)  # type: ignore[misc]


async def test_a_zone_created_in_flight_sends_the_fence_and_raises_the_alarm(
    gcs: Gcs, base_url: str
) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    await _in_flight(agent, delivery["id"])
    created = expect(
        await gcs.operator.post("/api/zones", json=zone("crane", ON_THE_FIRST_LEG)), 201
    )

    update = await agent.expect(UpdateFence)
    assert (update.delivery_id, update.revision) == (delivery["id"], 1)
    assert [(z.name, z.inclusion, z.radius_m) for z in update.fence] == [("crane", False, 15.0)]
    detail = expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}"), 200)
    assert detail["status"] == "in_flight"
    [alarm] = [e for e in detail["events"] if e["kind"] == "airspace_changed"]
    assert alarm["body"]["zone_id"] == created["id"] and alarm["body"]["leg"] == 1
    assert alarm["body"]["direction"] == "outbound" and alarm["body"]["gf_action"] == 2
    assert "leg 1" in alarm["message"] and "'crane'" in alarm["message"]
    assert "PX4 holds at the fence's edge (GF_ACTION 2)" in alarm["message"]
    audit = expect(
        await gcs.admin.get(
            "/api/audit", params={"entity_type": "delivery", "entity_id": str(delivery["id"])}
        ),
        200,
    )
    [pushed] = [e for e in audit["items"] if e["action"] == "delivery.fence_update"]
    assert pushed["detail"]["revision"] == 1 and pushed["detail"]["zones"] == ["crane"]

    expect(await gcs.operator.delete(f"/api/zones/{created['id']}"), 204)
    cleared = await agent.expect(UpdateFence)
    assert (cleared.revision, cleared.fence) == (2, [])
    await agent.close()


async def test_a_zone_that_leaves_the_fence_as_it_was_sends_nothing(
    gcs: Gcs, base_url: str
) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    await _in_flight(agent, delivery["id"])
    # PX4's fence holds no obstacles, and a keep-out zone active only from 2099 is not active now.
    expect(await gcs.operator.post("/api/zones", json=zone("mast", FAR_AWAY, kind="obstacle")), 201)
    later = zone("fair", FAR_AWAY, active_from="2099-01-01T00:00:00Z")
    expect(await gcs.operator.post("/api/zones", json=later), 201)
    expect(await gcs.operator.post("/api/zones", json=zone("stadium", FAR_AWAY)), 201)

    # The first fence the agent hears of is the stadium's: nothing came before it.
    update = await agent.expect(UpdateFence)
    assert update.revision == 1 and [z.name for z in update.fence] == ["stadium"]
    detail = expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}"), 200)
    assert [e for e in detail["events"] if e["kind"] == "airspace_changed"] == []
    await agent.close()


async def test_a_vehicle_offline_gets_the_fence_when_its_agent_connects_again(
    gcs: Gcs, base_url: str
) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    await _in_flight(agent, delivery["id"])
    await agent.close()
    expect(await gcs.operator.post("/api/zones", json=zone("crane", ON_THE_FIRST_LEG)), 201)

    hello = Hello(
        protocol_version=PROTOCOL_VERSION,
        agent_version="fake-1",
        state=S.ENROUTE,
        delivery_id=delivery["id"],
    )
    again = await FakeAgent.connect(base_url, agent.token, hello)
    update = await again.expect(UpdateFence)
    assert (update.delivery_id, update.revision) == (delivery["id"], 1)
    assert [z.name for z in update.fence] == ["crane"]
    await again.close()


async def test_a_zone_write_stands_when_bringing_the_deliveries_up_to_it_fails(
    gcs: Gcs, base_url: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The zone is committed before the deliveries are looked at again: a failure there is
    logged, leaves each delivery as it was and answers the write as done, never a 500."""
    agent, delivery = await started_delivery(gcs, base_url)
    await _in_flight(agent, delivery["id"])

    async def broken(*_args: Any, **_kwargs: Any) -> Any:
        raise RuntimeError("route check failed")

    monkeypatch.setattr(fence_updates.airspace, "route_violations", broken)
    created = expect(
        await gcs.operator.post("/api/zones", json=zone("crane", ON_THE_FIRST_LEG)), 201
    )
    assert expect(await gcs.viewer.get(f"/api/zones/{created['id']}"), 200)["name"] == "crane"
    detail = expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}"), 200)
    assert not [e for e in detail["events"] if e["kind"] == "airspace_changed"]
    monkeypatch.undo()  # the next write brings the delivery up to both zones
    expect(await gcs.operator.post("/api/zones", json=zone("crane 2", ON_THE_FIRST_LEG)), 201)
    update = await agent.expect(UpdateFence)
    assert sorted(z.name for z in update.fence) == ["crane", "crane 2"]
