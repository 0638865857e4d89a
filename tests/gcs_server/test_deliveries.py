"""Deliveries: planning with full validation, nothing stored on refusal, listing, detail with history."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta
from typing import Any

import pytest
from sqlalchemy import func, select

from gcs_server.models import Delivery, DeliveryEvent, DeliveryPoint, TrackPoint
from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.geo import GeoPoint, LocalProjection, Ned
from tests.support.gcs import Gcs
from tests.support.gcs_client import HOME, expect, sample_points


def far_point(north_m: float, up_m: float = 30.0) -> dict[str, float]:
    point = LocalProjection.at(GeoPoint(**HOME)).to_geo(Ned(north_m, 0.0, -up_m))
    return point.model_dump()


async def _rows(gcs: Gcs) -> tuple[int, int]:
    async with gcs.runtime.sessions() as session:
        deliveries = await session.scalar(select(func.count()).select_from(Delivery))
        points = await session.scalar(select(func.count()).select_from(DeliveryPoint))
    return int(deliveries or 0), int(points or 0)


async def test_a_planned_delivery_keeps_its_points_in_order_and_assigns_the_parcel(
    gcs: Gcs,
) -> None:
    vehicle, _ = await gcs.create_vehicle()
    parcel = await gcs.create_parcel()
    delivery = await gcs.create_delivery(parcel_id=parcel["id"], vehicle_id=vehicle["id"])
    assert delivery["status"] == "planned" and delivery["points"] == sample_points()
    assert (delivery["parcel_id"], delivery["vehicle_id"], delivery["tracking_code"]) == (
        parcel["id"],
        vehicle["id"],
        parcel["tracking_code"],
    )
    assert delivery["landing"]["use_vision"] is True
    assert delivery["route_length_m"] == pytest.approx(120, abs=5)
    assert 60 < delivery["estimated_flight_time_s"] < 21 * 60
    assert expect(await gcs.viewer.get(f"/api/parcels/{parcel['id']}"), 200)["status"] == "assigned"


async def test_refusals_say_why_and_store_nothing(gcs: Gcs) -> None:
    vehicle, _ = await gcs.create_vehicle(limits={"max_payload_kg": 2.0})
    parcel = await gcs.create_parcel(weight_kg=3.0)
    light = await gcs.create_parcel(weight_kg=1.0)
    points = sample_points()
    cases: list[tuple[dict[str, Any], int, str]] = [
        ({"parcel_id": 999999, "vehicle_id": vehicle["id"], "points": points}, 422, "parcel 999999 does not exist"),
        ({"parcel_id": light["id"], "vehicle_id": 999999, "points": points}, 422, "vehicle 999999 does not exist"),
        ({"parcel_id": parcel["id"], "vehicle_id": vehicle["id"], "points": points}, 422, "weighs 3 kg; vehicle"),
        ({"parcel_id": light["id"], "vehicle_id": vehicle["id"], "points": points[:1]}, 422, "at least 2 delivery points"),
        ({"parcel_id": light["id"], "vehicle_id": vehicle["id"], "points": [points[0], points[1], points[1], points[2]]}, 422, "point 3 (waypoint) repeats"),
        ({"parcel_id": light["id"], "vehicle_id": vehicle["id"], "points": [points[0], {**points[1], "alt_amsl": 9000.0}, points[2]]}, 422, "outside"),
        ({"parcel_id": light["id"], "vehicle_id": vehicle["id"], "points": [points[0], far_point(6000), far_point(6000, 0)]}, 422, "the round trip needs about"),
        ({"parcel_id": light["id"], "vehicle_id": vehicle["id"], "points": [points[0], {**points[1], "lat": 90.5}]}, 422, "points.1.lat"),
        ({"parcel_id": light["id"], "vehicle_id": vehicle["id"], "points": [points[0], {"lat": 1, "lon": 2}]}, 422, "alt_amsl"),
    ]  # fmt: skip
    for body, status, message in cases:
        answer = expect(await gcs.operator.post("/api/deliveries", json=body), status)
        assert message in answer["detail"], (message, answer)
    assert await _rows(gcs) == (0, 0)
    for parcel_id in (parcel["id"], light["id"]):
        assert (
            expect(await gcs.viewer.get(f"/api/parcels/{parcel_id}"), 200)["status"] == "registered"
        )
    route_error = expect(await gcs.operator.post("/api/deliveries", json=cases[4][0]), 422)
    assert route_error["point_index"] == 2


async def test_a_parcel_goes_on_one_delivery_at_a_time(gcs: Gcs) -> None:
    first = await gcs.create_delivery()
    again = await gcs.operator.post(
        "/api/deliveries",
        json={
            "parcel_id": first["parcel_id"],
            "vehicle_id": first["vehicle_id"],
            "points": sample_points(),
        },
    )
    assert expect(again, 409)["detail"].endswith(
        "is assigned; only registered or returned parcels can be sent"
    )
    expect(await gcs.operator.post(f"/api/deliveries/{first['id']}/cancel"), 200)
    assert (
        expect(await gcs.viewer.get(f"/api/parcels/{first['parcel_id']}"), 200)["status"]
        == "registered"
    )
    await gcs.create_delivery(parcel_id=first["parcel_id"], vehicle_id=first["vehicle_id"])


async def test_disabled_vehicles_take_no_deliveries(gcs: Gcs) -> None:
    vehicle, _ = await gcs.create_vehicle()
    expect(await gcs.admin.patch(f"/api/vehicles/{vehicle['id']}", json={"disabled": True}), 200)
    parcel = await gcs.create_parcel()
    refused = await gcs.operator.post(
        "/api/deliveries",
        json={"parcel_id": parcel["id"], "vehicle_id": vehicle["id"], "points": sample_points()},
    )
    assert expect(refused, 409)["detail"] == f"vehicle {vehicle['name']!r} is disabled"


async def test_listing_filters_by_status_vehicle_and_date_with_pages(gcs: Gcs) -> None:
    one, _ = await gcs.create_vehicle()
    two, _ = await gcs.create_vehicle()
    made = [await gcs.create_delivery(vehicle_id=one["id"]) for _ in range(3)] + [
        await gcs.create_delivery(vehicle_id=two["id"])
    ]
    expect(await gcs.operator.post(f"/api/deliveries/{made[0]['id']}/cancel"), 200)
    everything = expect(await gcs.viewer.get("/api/deliveries"), 200)
    assert everything["total"] == 4 and [d["id"] for d in everything["items"]] == [
        d["id"] for d in reversed(made)
    ]
    assert "points" not in everything["items"][0]
    by_vehicle = expect(
        await gcs.viewer.get(
            "/api/deliveries", params={"vehicle_id": one["id"], "status": "planned"}
        ),
        200,
    )
    assert [d["id"] for d in by_vehicle["items"]] == [made[2]["id"], made[1]["id"]]
    paged = expect(await gcs.viewer.get("/api/deliveries", params={"limit": 1, "offset": 1}), 200)
    assert (paged["total"], [d["id"] for d in paged["items"]]) == (4, [made[2]["id"]])
    async with gcs.runtime.sessions() as session:  # one delivery from last week
        old = await session.get(Delivery, made[3]["id"])
        assert old is not None
        old.created_at = datetime.now(UTC) - timedelta(days=7)
        await session.commit()
    window = {
        "created_from": (datetime.now(UTC) - timedelta(days=8)).isoformat(),
        "created_to": (datetime.now(UTC) - timedelta(days=6)).isoformat(),
    }
    assert [
        d["id"]
        for d in expect(await gcs.viewer.get("/api/deliveries", params=window), 200)["items"]
    ] == [made[3]["id"]]
    assert (await gcs.viewer.get("/api/deliveries", params={"status": "flying"})).status_code == 422


async def test_detail_holds_events_commands_and_track_in_time_order(gcs: Gcs) -> None:
    delivery = await gcs.create_delivery()
    expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    t0 = datetime.now(UTC)
    async with gcs.runtime.sessions() as session:
        for i, state in enumerate((AgentState.TAKEOFF, AgentState.ENROUTE)):
            session.add(DeliveryEvent(event_id=f"ev{i}", vehicle_id=delivery["vehicle_id"], delivery_id=delivery["id"], seq=i,
                                      kind=EventKind.STATE_CHANGED, agent_state=state, body={"to": state.value}, ts=t0 + timedelta(seconds=i)))  # fmt: skip
        for i in (2, 0, 1):
            session.add(TrackPoint(delivery_id=delivery["id"], vehicle_id=delivery["vehicle_id"], ts=t0 + timedelta(seconds=i),
                                   lat=HOME["lat"], lon=HOME["lon"], alt_amsl=72.0 + i, battery_pct=90.0 - i, flight_mode="MISSION"))  # fmt: skip
        await session.commit()
    detail = expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}"), 200)
    assert [e["agent_state"] for e in detail["events"]] == ["takeoff", "enroute"]
    assert [c["action"] for c in detail["commands"]] == ["start"]
    assert [p["alt_amsl"] for p in detail["track"]] == [72.0, 73.0, 74.0]
    assert (
        detail["parcel"]["id"] == delivery["parcel_id"]
        and detail["vehicle"]["id"] == delivery["vehicle_id"]
    )
    assert (await gcs.viewer.get("/api/deliveries/2147483647")).status_code == 404
    assert (await gcs.viewer.get("/api/deliveries/2147483648")).status_code == 422
