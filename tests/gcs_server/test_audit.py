"""Every write leaves an audit entry: who, what, when."""

from __future__ import annotations

from tests.support.gcs import Gcs
from tests.support.gcs_client import expect


async def test_writes_are_audited_with_their_actor(gcs: Gcs) -> None:
    vehicle, _ = await gcs.create_vehicle()
    delivery = await gcs.create_delivery(vehicle_id=vehicle["id"])
    expect(
        await gcs.operator.patch(
            f"/api/parcels/{delivery['parcel_id']}", json={"description": "fragile"}
        ),
        200,
    )
    expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    expect(
        await gcs.operator.post(
            f"/api/deliveries/{delivery['id']}/commands", json={"action": "hold"}
        ),
        202,
    )
    operator = expect(await gcs.operator.get("/api/auth/me"), 200)["username"]
    admin = expect(await gcs.admin.get("/api/auth/me"), 200)["username"]
    log = expect(await gcs.admin.get("/api/audit", params={"limit": 100}), 200)["items"]
    seen = [
        (e["actor"], e["action"], e["entity_type"])
        for e in reversed(log)
        if e["action"] != "auth.login"
    ]
    assert seen == [
        ("system", "user.create", "user"),
        ("system", "user.create", "user"),
        ("system", "user.create", "user"),
        (admin, "vehicle.create", "vehicle"),
        (operator, "parcel.create", "parcel"),
        (operator, "delivery.create", "delivery"),
        (operator, "parcel.update", "parcel"),
        (operator, "vehicle.ops_status", "vehicle"),
        (operator, "delivery.command", "delivery"),
        (operator, "delivery.command", "delivery"),
    ]
    commands = expect(
        await gcs.admin.get(
            "/api/audit",
            params={
                "entity_type": "delivery",
                "entity_id": str(delivery["id"]),
                "action": "delivery.command",
            },
        ),
        200,
    )
    assert [e["detail"]["action"] for e in commands["items"]] == ["hold", "start"]
    assert all(e["at"] for e in log)


async def test_a_refused_write_leaves_no_audit_entry(gcs: Gcs) -> None:
    before = expect(await gcs.admin.get("/api/audit"), 200)["total"]
    expect(
        await gcs.operator.post(
            "/api/parcels",
            json={
                "weight_kg": 9,
                "recipient_name": "a",
                "recipient_phone": "123",
                "recipient_address": "b",
            },
        ),
        422,
    )
    expect(await gcs.operator.post("/api/deliveries/5/start"), 404)
    assert expect(await gcs.admin.get("/api/audit"), 200)["total"] == before


async def test_only_admins_read_the_audit_log(gcs: Gcs) -> None:
    assert (await gcs.operator.get("/api/audit")).status_code == 403
