"""Start and operator commands: state rules (409 with the reason), pending until answered, the dispatcher seam."""

from __future__ import annotations

import uuid

from sqlalchemy import update

from gcs_server.models import CommandRecord, Delivery
from gcs_server.services.dispatch import FenceChange
from skydrop_contracts.enums import AgentState, CommandStatus, DeliveryStatus
from tests.support.gcs import Gcs, RecordingDispatcher
from tests.support.gcs_client import expect


async def _set(gcs: Gcs, delivery_id: int, **values: object) -> None:
    async with gcs.runtime.sessions() as session:
        await session.execute(update(Delivery).where(Delivery.id == delivery_id).values(**values))
        await session.commit()


async def test_start_records_a_pending_command_and_hands_it_to_the_dispatcher(
    gcs: Gcs, dispatcher: RecordingDispatcher
) -> None:
    delivery = await gcs.create_delivery()
    body = expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    assert body["delivery"]["status"] == "starting" and body["delivery"]["started_at"]
    command = body["command"]
    assert (command["action"], command["status"], command["answered_at"]) == (
        "start",
        "pending",
        None,
    )
    uuid.UUID(command["command_id"])
    [(sent, with_delivery)] = dispatcher.sent
    assert str(sent.command_id) == command["command_id"] and sent.status is CommandStatus.PENDING
    assert (
        with_delivery.id == delivery["id"] and len(with_delivery.points) == 3
    )  # ready for assign_delivery
    me = expect(await gcs.operator.get("/api/auth/me"), 200)
    assert body["delivery"]["started_by_id"] == command["issued_by_id"] == me["id"]
    again = await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start")
    assert (
        expect(again, 409)["detail"]
        == f"delivery {delivery['id']} is starting; only a planned delivery can be started"
    )
    assert len(dispatcher.sent) == 1


async def test_a_vehicle_flies_one_delivery_at_a_time(gcs: Gcs) -> None:
    vehicle, _ = await gcs.create_vehicle()
    first, second = (
        await gcs.create_delivery(vehicle_id=vehicle["id"]),
        await gcs.create_delivery(vehicle_id=vehicle["id"]),
    )
    expect(await gcs.operator.post(f"/api/deliveries/{first['id']}/start"), 202)
    busy = await gcs.operator.post(f"/api/deliveries/{second['id']}/start")
    assert (
        expect(busy, 409)["detail"]
        == f"vehicle {vehicle['name']!r} is flying delivery {first['id']} (starting)"
    )
    assert (
        expect(await gcs.viewer.get(f"/api/deliveries/{second['id']}"), 200)["status"] == "planned"
    )


async def test_start_rechecks_the_route_against_the_vehicles_current_limits(gcs: Gcs) -> None:
    delivery = await gcs.create_delivery()
    expect(
        await gcs.admin.patch(
            f"/api/vehicles/{delivery['vehicle_id']}", json={"limits": {"flight_time_s": 60}}
        ),
        200,
    )
    refused = await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start")
    assert "the round trip needs about" in expect(refused, 422)["detail"]
    assert (
        expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}"), 200)["status"]
        == "planned"
    )


async def test_command_rules_follow_the_delivery_state(
    gcs: Gcs, dispatcher: RecordingDispatcher
) -> None:
    delivery = await gcs.create_delivery()
    url = f"/api/deliveries/{delivery['id']}/commands"
    planned = await gcs.operator.post(url, json={"action": "hold"})
    assert expect(planned, 409)["detail"] == (
        f"delivery {delivery['id']} is planned; hold needs a delivery under way (starting, in_flight or returning)"
    )
    expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    for action in ("hold", "land", "return_home", "abort"):
        assert (
            expect(await gcs.operator.post(url, json={"action": action}), 202)["status"]
            == "pending"
        )
    await _set(gcs, delivery["id"], status=DeliveryStatus.IN_FLIGHT, agent_state=AgentState.ENROUTE)
    not_holding = await gcs.operator.post(url, json={"action": "resume"})
    assert "is not holding (the agent reports enroute)" in expect(not_holding, 409)["detail"]
    await _set(gcs, delivery["id"], agent_state=AgentState.HOLD)
    assert (
        "already holding"
        in expect(await gcs.operator.post(url, json={"action": "hold"}), 409)["detail"]
    )
    expect(await gcs.operator.post(url, json={"action": "resume"}), 202)
    await _set(
        gcs, delivery["id"], status=DeliveryStatus.RETURNING, agent_state=AgentState.RETURNING
    )
    assert (
        "already returning home"
        in expect(await gcs.operator.post(url, json={"action": "return_home"}), 409)["detail"]
    )
    await _set(gcs, delivery["id"], status=DeliveryStatus.COMPLETED)
    assert (
        "is completed"
        in expect(await gcs.operator.post(url, json={"action": "abort"}), 409)["detail"]
    )
    assert [c.action.value for c, _ in dispatcher.sent] == [
        "start",
        "hold",
        "land",
        "return_home",
        "abort",
        "resume",
    ]
    detail = expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}"), 200)
    assert {c["status"] for c in detail["commands"]} == {
        "pending"
    }  # nothing pretends to have flown


async def test_bad_commands_are_422_and_viewers_403(gcs: Gcs) -> None:
    delivery = await gcs.create_delivery()
    url = f"/api/deliveries/{delivery['id']}/commands"
    assert (
        await gcs.operator.post(url, json={"action": "start"})
    ).status_code == 422  # start has its own endpoint
    assert (await gcs.operator.post(url, json={"action": "fly"})).status_code == 422
    assert (await gcs.viewer.post(url, json={"action": "hold"})).status_code == 403
    assert (await gcs.viewer.post(f"/api/deliveries/{delivery['id']}/start")).status_code == 403
    assert (
        await gcs.operator.post("/api/deliveries/777/commands", json={"action": "hold"})
    ).status_code == 404


class _BrokenDispatcher:
    async def dispatch(self, command: CommandRecord, delivery: Delivery) -> None:
        raise ConnectionError("link down")

    async def fences_changed(self, changes: list[FenceChange]) -> None:
        raise ConnectionError("link down")


async def test_a_failing_dispatcher_leaves_the_command_recorded_and_pending(gcs: Gcs) -> None:
    gcs.runtime.dispatcher = _BrokenDispatcher()
    delivery = await gcs.create_delivery()
    body = expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    assert body["command"]["status"] == "pending"
    detail = expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}"), 200)
    assert [c["command_id"] for c in detail["commands"]] == [body["command"]["command_id"]]


async def test_cancel_only_before_start(gcs: Gcs) -> None:
    delivery = await gcs.create_delivery()
    expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    refused = await gcs.operator.post(f"/api/deliveries/{delivery['id']}/cancel")
    assert (
        expect(refused, 409)["detail"]
        == f"delivery {delivery['id']} is starting; only a planned delivery can be cancelled"
    )
