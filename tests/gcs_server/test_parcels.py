"""Parcels: registration rules, search and pagination, changes and cancellation."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import pytest
from sqlalchemy import func, select

from gcs_server.models import Parcel
from tests.support.gcs import Gcs
from tests.support.gcs_client import expect

VALID = {
    "weight_kg": 2.0,
    "recipient_name": "Min",
    "recipient_phone": "010-1234-5678",
    "recipient_address": "Roof 2",
}


async def _count(gcs: Gcs) -> int:
    async with gcs.runtime.sessions() as session:
        return int(await session.scalar(select(func.count()).select_from(Parcel)) or 0)


async def test_a_registered_parcel_gets_a_tracking_code(gcs: Gcs) -> None:
    parcel = await gcs.create_parcel(
        description="medicine", sender_name="Clinic", length_m=0.3, width_m=0.2, height_m=0.1
    )
    assert parcel["status"] == "registered" and parcel["tracking_code"].startswith("SD-")
    assert (parcel["recipient_name"], parcel["weight_kg"], parcel["length_m"]) == (
        "Ji-woo Park",
        1.5,
        0.3,
    )
    assert expect(await gcs.viewer.get(f"/api/parcels/{parcel['id']}"), 200) == parcel


@pytest.mark.parametrize(
    ("change", "where"),
    [
        ({"weight_kg": 0}, "weight_kg"),
        ({"weight_kg": -1}, "weight_kg"),
        ({"recipient_phone": "call me"}, "recipient_phone"),
        ({"recipient_name": ""}, "recipient_name"),
        ({"recipient_address": "a\x00b"}, "recipient_address"),
        ({"length_m": 0}, "length_m"),
        ({"colour": "red"}, "colour"),
    ],
)
async def test_bad_parcels_are_422_and_nothing_is_stored(
    gcs: Gcs, change: dict[str, object], where: str
) -> None:
    body = expect(await gcs.operator.post("/api/parcels", json={**VALID, **change}), 422)
    assert where in body["detail"]
    assert await _count(gcs) == 0


async def test_weight_over_the_payload_and_nan_are_refused(gcs: Gcs) -> None:
    over = expect(await gcs.operator.post("/api/parcels", json={**VALID, "weight_kg": 5.01}), 422)
    assert over["detail"] == "a parcel of 5.01 kg is over the 5 kg payload limit"
    raw = '{"weight_kg": NaN, "recipient_name": "a", "recipient_phone": "123", "recipient_address": "b"}'
    nan = await gcs.operator.post(
        "/api/parcels", content=raw, headers={"content-type": "application/json"}
    )
    assert nan.status_code == 422
    assert await _count(gcs) == 0


async def test_listing_filters_and_pages(gcs: Gcs) -> None:
    created = [
        await gcs.create_parcel(recipient_name=f"Recipient {i}", recipient_address=f"Street {i}%")
        for i in range(5)
    ]
    expect(await gcs.operator.post(f"/api/parcels/{created[0]['id']}/cancel"), 200)
    page = expect(await gcs.viewer.get("/api/parcels", params={"limit": 2, "offset": 1}), 200)
    assert page["total"] == 5 and [p["id"] for p in page["items"]] == [
        created[3]["id"],
        created[2]["id"],
    ]
    cancelled = expect(await gcs.viewer.get("/api/parcels", params={"status": "cancelled"}), 200)
    assert [p["id"] for p in cancelled["items"]] == [created[0]["id"]]
    both = expect(
        await gcs.viewer.get(
            "/api/parcels", params=[("status", "cancelled"), ("status", "registered")]
        ),
        200,
    )
    assert both["total"] == 5
    found = expect(await gcs.viewer.get("/api/parcels", params={"q": "recipient 3"}), 200)
    assert [p["id"] for p in found["items"]] == [created[3]["id"]]
    assert (
        expect(await gcs.viewer.get("/api/parcels", params={"q": "%"}), 200)["total"] == 5
    )  # % is literal
    assert (
        expect(
            await gcs.viewer.get("/api/parcels", params={"q": created[1]["tracking_code"].lower()}),
            200,
        )["total"]
        == 1
    )
    now = datetime.now(UTC)
    later = {"created_from": (now + timedelta(minutes=1)).isoformat()}
    assert expect(await gcs.viewer.get("/api/parcels", params=later), 200)["total"] == 0
    window = {
        "created_from": (now - timedelta(hours=1)).isoformat(),
        "created_to": (now + timedelta(hours=1)).isoformat(),
    }
    assert expect(await gcs.viewer.get("/api/parcels", params=window), 200)["total"] == 5
    naive = await gcs.viewer.get("/api/parcels", params={"created_from": "2026-01-01T00:00:00"})
    assert naive.status_code == 422  # a time without zone is ambiguous
    assert (await gcs.viewer.get("/api/parcels", params={"limit": 0})).status_code == 422
    nul = await gcs.viewer.get(
        "/api/parcels", params={"q": "a\x00b"}
    )  # PostgreSQL cannot even compare it
    assert "control character" in expect(nul, 422)["detail"]


async def test_update_changes_only_given_fields(gcs: Gcs) -> None:
    parcel = await gcs.create_parcel()
    updated = expect(
        await gcs.operator.patch(
            f"/api/parcels/{parcel['id']}", json={"weight_kg": 3.0, "length_m": None}
        ),
        200,
    )
    assert updated["weight_kg"] == 3.0 and updated["recipient_name"] == parcel["recipient_name"]
    emptied = await gcs.operator.patch(
        f"/api/parcels/{parcel['id']}", json={"recipient_name": None}
    )
    assert expect(emptied, 422)["detail"] == "these fields cannot be emptied: recipient_name"
    assert (
        await gcs.viewer.patch(f"/api/parcels/{parcel['id']}", json={"weight_kg": 1})
    ).status_code == 403
    assert (
        await gcs.operator.patch("/api/parcels/99999", json={"weight_kg": 1})
    ).status_code == 404


async def test_cancel_rules(gcs: Gcs) -> None:
    planned = await gcs.create_delivery()
    parcel_id = planned["parcel_id"]
    assert expect(await gcs.viewer.get(f"/api/parcels/{parcel_id}"), 200)["status"] == "assigned"
    cancelled = expect(await gcs.operator.post(f"/api/parcels/{parcel_id}/cancel"), 200)
    assert cancelled["status"] == "cancelled"
    delivery = expect(await gcs.viewer.get(f"/api/deliveries/{planned['id']}"), 200)
    assert (delivery["status"], delivery["result"]) == ("cancelled", "cancelled with its parcel")
    again = await gcs.operator.post(f"/api/parcels/{parcel_id}/cancel")
    assert expect(again, 409)["detail"].endswith("is cancelled and cannot be cancelled")
    started = await gcs.create_delivery()
    expect(await gcs.operator.post(f"/api/deliveries/{started['id']}/start"), 202)
    in_use = await gcs.operator.post(f"/api/parcels/{started['parcel_id']}/cancel")
    assert "on a delivery under way" in expect(in_use, 409)["detail"]
    changing = await gcs.operator.patch(
        f"/api/parcels/{started['parcel_id']}", json={"weight_kg": 1.0}
    )
    assert changing.status_code == 409
