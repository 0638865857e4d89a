"""Routes against zones through the API: delivery create and start, route check, route planning."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta
from typing import Any

from gcs_server.models import Parcel
from tests.support.gcs import Gcs
from tests.support.gcs_client import DESTINATION, HOME, expect, sample_points

WAYPOINT = sample_points()[1]  # 30 m up, between the pad and the roof


def circle(centre: dict[str, float], radius_m: float, **fields: Any) -> dict[str, Any]:
    return {
        "name": "helipad",
        "geometry": {
            "type": "circle",
            "center": {"lat": centre["lat"], "lon": centre["lon"]},
            "radius_m": radius_m,
        },
        "floor_amsl_m": 0.0,
        "ceiling_amsl_m": 300.0,
        **fields,
    }


def handover_building() -> dict[str, Any]:
    """The default world's roof the destination marker is on (drone_agent/sim/worlds/default.toml)."""
    return circle(
        DESTINATION, 7.0, name="handover", kind="obstacle", floor_amsl_m=72.0, ceiling_amsl_m=84.0
    )


async def test_a_delivery_across_an_active_zone_is_422_naming_zone_and_leg(gcs: Gcs) -> None:
    zone = expect(await gcs.operator.post("/api/zones", json=circle(WAYPOINT, 15.0)), 201)
    parcel = await gcs.create_parcel()
    vehicle, _ = await gcs.create_vehicle()
    body = {"parcel_id": parcel["id"], "vehicle_id": vehicle["id"], "points": sample_points()}
    answer = expect(await gcs.operator.post("/api/deliveries", json=body), 422)
    assert answer["detail"].startswith(
        "leg 1 (point 1 (start) → point 2 (waypoint), outbound) crosses keep-out zone 'helipad'"
    )
    assert (answer["zone_id"], answer["leg"], answer["direction"]) == (zone["id"], 1, "outbound")
    assert {(v["leg"], v["direction"]) for v in answer["violations"]} == {
        (1, "outbound"),
        (2, "outbound"),
        (2, "return"),
        (1, "return"),
    }
    async with gcs.runtime.sessions() as session:
        assert (await session.get(Parcel, parcel["id"])).status.value == "registered"  # type: ignore[union-attr]
    assert expect(await gcs.viewer.get("/api/deliveries"), 200)["total"] == 0


async def test_zones_count_only_while_active_and_the_roof_pad_is_landable(gcs: Gcs) -> None:
    expect(await gcs.operator.post("/api/zones", json=handover_building()), 201)
    tomorrow = datetime.now(UTC) + timedelta(days=1)
    later = circle(
        WAYPOINT,
        15.0,
        active_from=tomorrow.isoformat(),
        active_until=(tomorrow + timedelta(hours=2)).isoformat(),
    )
    expect(await gcs.operator.post("/api/zones", json=later), 201)
    await gcs.create_delivery()
    low = [HOME, {**WAYPOINT, "alt_amsl": 75.0}, DESTINATION]  # through the wall
    answer = expect(await gcs.viewer.post("/api/routes/check", json={"points": low}), 422)
    assert "comes too close to obstacle 'handover'" in answer["detail"]
    assert answer["leg"] == 2


async def test_a_zone_added_after_planning_stops_the_start(gcs: Gcs, dispatcher: Any) -> None:
    delivery = await gcs.create_delivery()
    expect(await gcs.operator.post("/api/zones", json=circle(DESTINATION, 20.0)), 201)
    answer = expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 422)
    assert "crosses keep-out zone 'helipad'" in answer["detail"]
    assert expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}"), 200)["status"] == (
        "planned"
    )
    assert dispatcher.sent == []


async def test_a_planned_route_goes_around_the_zone_and_is_accepted(gcs: Gcs) -> None:
    expect(await gcs.operator.post("/api/zones", json=circle(WAYPOINT, 15.0)), 201)
    expect(await gcs.operator.post("/api/zones", json=handover_building()), 201)
    vehicle, _ = await gcs.create_vehicle()
    body = {"start": HOME, "destination": DESTINATION, "cruise_alt_amsl_m": 100.0}
    planned = expect(
        await gcs.viewer.post("/api/routes/plan", json={**body, "vehicle_id": vehicle["id"]}), 200
    )
    points = planned["points"]
    assert points[0] == HOME and points[-1] == DESTINATION
    assert {p["alt_amsl"] for p in points[1:-1]} == {100.0}
    direct = expect(
        await gcs.viewer.post("/api/routes/check", json={"points": [HOME, DESTINATION]}), 422
    )
    assert planned["length_m"] > 0 and direct["leg"] == 1
    await gcs.create_delivery(points=points, vehicle_id=vehicle["id"])


async def test_planning_says_why_no_route_exists(gcs: Gcs) -> None:
    expect(await gcs.operator.post("/api/zones", json=handover_building()), 201)
    body = {"start": HOME, "destination": DESTINATION, "cruise_alt_amsl_m": 86.0}
    answer = expect(await gcs.viewer.post("/api/routes/plan", json=body), 422)
    assert answer["detail"].startswith("the destination is within 10 m of obstacle 'handover'")
    expect(await gcs.operator.post("/api/zones", json=circle(HOME, 60.0, name="ring")), 201)
    answer = expect(
        await gcs.viewer.post("/api/routes/plan", json={**body, "cruise_alt_amsl_m": 100.0}), 422
    )
    assert "the start is within 10 m of keep_out 'ring'" in answer["detail"]
