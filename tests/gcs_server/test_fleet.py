"""Vehicle operational status: maintenance set by an admin, in flight from the start, turnaround after landing."""

from __future__ import annotations

from datetime import timedelta

from gcs_server.config import Settings
from gcs_server.models import Vehicle, utc_now
from gcs_server.services import fleet
from gcs_server.services.agent_events import record_event
from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.link import Event
from tests.support.gcs import Gcs
from tests.support.gcs_client import expect


async def _audited_statuses(gcs: Gcs, vehicle_id: int) -> list[tuple[str, list[str]]]:
    entries = expect(
        await gcs.admin.get(
            "/api/audit",
            params={
                "entity_type": "vehicle",
                "entity_id": str(vehicle_id),
                "action": "vehicle.ops_status",
            },
        ),
        200,
    )["items"]
    return [(e["actor"], e["detail"]["status"]) for e in reversed(entries)]


async def test_maintenance_needs_an_admin_and_a_reason_and_stops_every_start(gcs: Gcs) -> None:
    delivery = await gcs.create_delivery()
    vehicle_id = delivery["vehicle_id"]
    url = f"/api/vehicles/{vehicle_id}/ops-status"
    expect(await gcs.operator.put(url, json={"status": "maintenance", "reason": "prop"}), 403)
    expect(await gcs.admin.put(url, json={"status": "maintenance"}), 422)
    expect(await gcs.admin.put(url, json={"status": "in_flight"}), 422)
    vehicle = expect(
        await gcs.admin.put(url, json={"status": "maintenance", "reason": "cracked propeller"}), 200
    )
    assert (vehicle["ops_status"], vehicle["ops_reason"]) == ("maintenance", "cracked propeller")
    refused = expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 409)
    assert "maintenance (cracked propeller)" in refused["detail"]
    # Nothing moved: the delivery is still planned, no command was recorded.
    assert (
        expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}"), 200)["status"]
        == "planned"
    )

    expect(await gcs.admin.put(url, json={"status": "available"}), 200)
    expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    listed = expect(await gcs.viewer.get("/api/fleet"), 200)
    mine = next(v for v in listed if v["vehicle"]["id"] == vehicle_id)
    assert mine["vehicle"]["ops_status"] == "in_flight"
    assert mine["delivery"]["id"] == delivery["id"] and 0 <= mine["delivery"]["progress"] <= 1
    # In flight, an admin cannot pull it into maintenance: the delivery must end first.
    busy = expect(await gcs.admin.put(url, json={"status": "maintenance", "reason": "x"}), 409)
    assert f"flying delivery {delivery['id']}" in busy["detail"]
    admin = expect(await gcs.admin.get("/api/auth/me"), 200)["username"]
    operator = expect(await gcs.operator.get("/api/auth/me"), 200)["username"]
    assert await _audited_statuses(gcs, vehicle_id) == [
        (admin, ["available", "maintenance"]),
        (admin, ["maintenance", "available"]),
        (operator, ["available", "in_flight"]),
    ]


async def test_a_landing_starts_the_turnaround_which_ends_by_time_or_a_charged_battery(
    gcs: Gcs,
) -> None:
    delivery = await gcs.create_delivery()
    vehicle_id = delivery["vehicle_id"]
    expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    async with gcs.runtime.sessions() as session:
        for state in (AgentState.TAKEOFF, AgentState.COMPLETED):
            kind = (
                EventKind.STATE_CHANGED
                if state is AgentState.TAKEOFF
                else EventKind.PARCEL_RELEASED
            )
            event = Event(seq=0, delivery_id=delivery["id"], kind=kind, state=state)
            assert await record_event(session, vehicle_id, event, utc_now()) is not None
    vehicle = expect(await gcs.viewer.get(f"/api/vehicles/{vehicle_id}"), 200)
    assert vehicle["ops_status"] == "turnaround"

    settings = Settings.model_validate(gcs.settings.model_dump() | {"turnaround_s": 600.0})
    async with gcs.runtime.sessions() as session:
        row = await session.get_one(Vehicle, vehicle_id)
        landed = row.ops_changed_at
        assert not fleet.turnaround_over(row, settings, landed + timedelta(seconds=599))
        assert fleet.turnaround_over(row, settings, landed + timedelta(seconds=600))
        # A swapped pack, reported after the landing, ends it at once; one reported before does not.
        row.battery_pct, row.last_seen_at = 99.0, landed - timedelta(seconds=1)
        assert not fleet.turnaround_over(row, settings, landed + timedelta(seconds=1))
        row.last_seen_at = landed + timedelta(seconds=1)
        assert fleet.turnaround_over(row, settings, landed + timedelta(seconds=2))
        row.battery_pct = 60.0
        assert not fleet.turnaround_over(row, settings, landed + timedelta(seconds=2))
    # The test settings have no turnaround time: the next read of the fleet ends it.
    listed = expect(await gcs.viewer.get("/api/fleet"), 200)
    assert (
        next(v for v in listed if v["vehicle"]["id"] == vehicle_id)["vehicle"]["ops_status"]
        == "available"
    )
    statuses = [s for _, s in await _audited_statuses(gcs, vehicle_id)]
    assert statuses == [
        ["available", "in_flight"],
        ["in_flight", "turnaround"],
        ["turnaround", "available"],
    ]
