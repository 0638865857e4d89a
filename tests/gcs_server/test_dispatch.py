"""Dispatch: destination pads, the queue, plans that explain themselves, applying all or nothing."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from gcs_server.config import Settings
from tests.conftest import settings_for
from tests.support.gcs import Gcs
from tests.support.gcs_client import HOME, expect


@pytest.fixture
def gcs_settings(database_url: str, tmp_path: Path) -> Settings:
    # Registration accepts parcels heavier than the default vehicle carries.
    return settings_for(database_url, tmp_path, max_parcel_weight_kg=20.0)


#: About 111 m per 0.001° of latitude.
_DEG_PER_M = 1 / 111_195.0


def _north_of_home(metres: float, alt: float = HOME["alt_amsl"]) -> dict[str, float]:
    return {"lat": HOME["lat"] + metres * _DEG_PER_M, "lon": HOME["lon"], "alt_amsl": alt}


async def _pad(gcs: Gcs, name: str, north_m: float, **fields: Any) -> dict[str, Any]:
    body = {"name": name, "position": _north_of_home(north_m, 80.0), **fields}
    return expect(await gcs.operator.post("/api/pads", json=body), 201)


async def _vehicle_at(gcs: Gcs, north_m: float, **limits: float) -> dict[str, Any]:
    vehicle, _ = await gcs.create_vehicle(home=_north_of_home(north_m), limits=limits)
    return vehicle


async def _plan(gcs: Gcs, **body: Any) -> dict[str, Any]:
    return expect(await gcs.operator.post("/api/dispatch/plan", json=body), 200)


async def test_each_parcel_goes_to_the_nearest_able_vehicle_and_the_rest_are_explained(
    gcs: Gcs,
) -> None:
    near = await _pad(gcs, "Clinic roof", 400)
    far = await _pad(gcs, "Far farm", 60_000, has_marker=False)
    south = await _vehicle_at(gcs, 0)
    north = await _vehicle_at(gcs, 300)
    lifter = await _vehicle_at(gcs, -200, max_payload_kg=8)
    light = await gcs.create_parcel(destination_pad_id=near["id"], weight_kg=1)
    urgent = await gcs.create_parcel(destination_pad_id=near["id"], weight_kg=2, priority=5)
    heavy = await gcs.create_parcel(destination_pad_id=near["id"], weight_kg=7)
    too_heavy = await gcs.create_parcel(destination_pad_id=near["id"], weight_kg=9.5)
    unreachable = await gcs.create_parcel(destination_pad_id=far["id"], weight_kg=1)
    await gcs.create_parcel(weight_kg=1)  # no pad: planned by hand, not queued

    queue = expect(await gcs.viewer.get("/api/dispatch/queue"), 200)
    assert [q["parcel"]["id"] for q in queue] == [
        urgent["id"], light["id"], heavy["id"], too_heavy["id"], unreachable["id"],
    ]  # fmt: skip

    plan = await _plan(gcs)
    chosen = {a["parcel_id"]: a for a in plan["assignments"]}
    # The urgent parcel is first and gets the nearest home pad; the next nearest takes the
    # light one; the heavy one needs the only vehicle that lifts it.
    assert chosen[urgent["id"]]["vehicle_id"] == north["id"]
    assert chosen[light["id"]]["vehicle_id"] == south["id"]
    assert chosen[heavy["id"]]["vehicle_id"] == lifter["id"]
    first = chosen[urgent["id"]]
    assert first["why"].startswith(f"{north['name']}: nearest free vehicle of 3 able (100 m")
    assert first["points"][0] == north["home"] and first["points"][-1] == near["position"]
    assert first["round_trip_s"] <= first["usable_s"]
    why = {u["parcel_id"]: u["why"] for u in plan["unplaced"]}
    assert (
        why[too_heavy["id"]] == "9.5 kg is more than any available vehicle carries (at most 8 kg)"
    )
    assert why[unreachable["id"]].startswith("no vehicle's battery reaches Far farm and back")

    applied = expect(
        await gcs.operator.post(
            "/api/dispatch/apply",
            json={"assignments": [{"parcel_id": a["parcel_id"], "vehicle_id": a["vehicle_id"]}
                                  for a in plan["assignments"]]},
        ),
        201,
    )  # fmt: skip
    assert len(applied["delivery_ids"]) == 3
    delivery = expect(await gcs.viewer.get(f"/api/deliveries/{applied['delivery_ids'][0]}"), 200)
    assert delivery["parcel_id"] == urgent["id"] and delivery["status"] == "planned"
    assert delivery["points"] == first["points"] and delivery["landing"]["use_vision"] is True

    # The vehicles now have planned deliveries: dispatch never hands them another.
    again = await _plan(gcs, parcel_ids=[unreachable["id"]])
    assert again["assignments"] == []
    assert again["unplaced"][0]["why"] == "no vehicle is available (3 with a planned delivery)"

    # Its route ends on the pad it was planned for: another pad is refused, other edits are not.
    moved = await gcs.operator.patch(
        f"/api/parcels/{urgent['id']}", json={"destination_pad_id": far["id"]}
    )
    assert moved.status_code == 409 and f"delivery {delivery['id']}" in moved.json()["detail"]
    kept = expect(await gcs.viewer.get(f"/api/parcels/{urgent['id']}"), 200)
    assert kept["destination_pad_id"] == near["id"]
    same = {"destination_pad_id": near["id"], "priority": 7}
    assert (
        expect(await gcs.operator.patch(f"/api/parcels/{urgent['id']}", json=same), 200)["priority"]
        == 7
    )


async def test_apply_is_all_or_nothing_when_a_vehicle_goes_into_maintenance_meanwhile(
    gcs: Gcs,
) -> None:
    pad = await _pad(gcs, "Library", 500)
    first, second = await _vehicle_at(gcs, 0), await _vehicle_at(gcs, 100)
    parcels = [await gcs.create_parcel(destination_pad_id=pad["id"]) for _ in range(2)]
    plan = await _plan(gcs)
    assert {a["vehicle_id"] for a in plan["assignments"]} == {first["id"], second["id"]}
    expect(
        await gcs.admin.put(
            f"/api/vehicles/{first['id']}/ops-status",
            json={"status": "maintenance", "reason": "motor 3 hot"},
        ),
        200,
    )
    body = {
        "assignments": [
            {"parcel_id": a["parcel_id"], "vehicle_id": a["vehicle_id"]}
            for a in plan["assignments"]
        ]
    }
    refused = expect(await gcs.operator.post("/api/dispatch/apply", json=body), 409)
    assert "maintenance (motor 3 hot); plan again" in refused["detail"]
    assert expect(await gcs.viewer.get("/api/deliveries"), 200)["total"] == 0
    for parcel in parcels:
        assert (
            expect(await gcs.viewer.get(f"/api/parcels/{parcel['id']}"), 200)["status"]
            == "registered"
        )
    # Planned again, the remaining vehicle takes the first parcel and the other waits.
    plan = await _plan(gcs)
    assert [a["vehicle_id"] for a in plan["assignments"]] == [second["id"]]
    assert "taken by parcels ahead of it" in plan["unplaced"][0]["why"]


async def test_bad_dispatch_requests_are_clear_refusals(gcs: Gcs) -> None:
    pad = await _pad(gcs, "School", 300)
    expect(await gcs.operator.post("/api/pads", json={"name": "school", "position": HOME}), 409)
    expect(await gcs.operator.post("/api/parcels", json={
        "weight_kg": 1, "recipient_name": "A", "recipient_phone": "+82 10 1", "recipient_address": "x",
        "destination_pad_id": 999,
    }), 422)  # fmt: skip
    parcel = await gcs.create_parcel(destination_pad_id=pad["id"])
    # No vehicle at all.
    assert (await _plan(gcs))["unplaced"] == [
        {"parcel_id": parcel["id"], "tracking_code": parcel["tracking_code"],
         "why": "no vehicle is available"},
    ]  # fmt: skip
    vehicle = await _vehicle_at(gcs, 0)
    missing = expect(
        await gcs.operator.post("/api/dispatch/plan", json={"parcel_ids": [4242]}), 422
    )
    assert "4242 are not queued" in missing["detail"]
    twice = {"assignments": [{"parcel_id": parcel["id"], "vehicle_id": vehicle["id"]}] * 2}
    expect(await gcs.operator.post("/api/dispatch/apply", json=twice), 422)
    expect(await gcs.viewer.post("/api/dispatch/plan", json={}), 403)
    expect(await gcs.operator.post("/api/dispatch/apply", json={"assignments": []}), 422)
    ghost = {"assignments": [{"parcel_id": parcel["id"], "vehicle_id": 999}]}
    expect(await gcs.operator.post("/api/dispatch/apply", json=ghost), 422)
    assert expect(await gcs.viewer.get("/api/deliveries"), 200)["total"] == 0
