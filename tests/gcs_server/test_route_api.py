"""Route import/export endpoints and track export, through the API."""

from __future__ import annotations

import csv
import io
import json
from datetime import UTC, datetime, timedelta
from pathlib import Path

from gcs_server.models import TrackPoint
from tests.support.gcs import Gcs
from tests.support.gcs_client import HOME, expect, sample_points

QGC_PLAN = json.loads((Path(__file__).parent / "data" / "qgc_delivery.plan").read_text())


async def test_a_qgroundcontrol_plan_imports_and_a_delivery_exports_back(gcs: Gcs) -> None:
    vehicle, _ = await gcs.create_vehicle()
    imported = expect(
        await gcs.viewer.post(
            "/api/routes/import/plan", params={"vehicle_id": vehicle["id"]}, json=QGC_PLAN
        ),
        200,
    )
    assert [p["alt_amsl"] for p in imported["points"]] == [72.0, 102.0, 95.0, 84.0]
    assert imported["round_trip_time_s"] < imported["usable_flight_time_s"] == 1008
    delivery = await gcs.create_delivery(points=imported["points"], vehicle_id=vehicle["id"])
    exported = await gcs.viewer.get(f"/api/deliveries/{delivery['id']}/route.plan")
    assert f'filename="delivery-{delivery["id"]}.plan"' in exported.headers["content-disposition"]
    again = expect(await gcs.viewer.post("/api/routes/import/plan", json=exported.json()), 200)
    assert again["points"] == imported["points"]
    geo = expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}/route.geojson"), 200)
    assert geo["features"][0]["properties"]["delivery_id"] == delivery["id"]
    assert (
        expect(await gcs.viewer.post("/api/routes/import/geojson", json=geo), 200)["points"]
        == imported["points"]
    )


async def test_import_errors_are_422_with_the_reason(gcs: Gcs) -> None:
    survey = {
        **QGC_PLAN,
        "mission": {
            **QGC_PLAN["mission"],
            "items": [{"type": "ComplexItem", "complexItemType": "survey"}],
        },
    }
    answer = expect(await gcs.viewer.post("/api/routes/import/plan", json=survey), 422)
    assert (
        answer["detail"]
        == "mission item 1: a survey cannot be a delivery route; use simple waypoints"
    )
    flat = {"type": "LineString", "coordinates": [[127.0, 36.0], [127.1, 36.1]]}
    assert (
        "altitude AMSL"
        in expect(await gcs.viewer.post("/api/routes/import/geojson", json=flat), 422)["detail"]
    )
    short = {"type": "LineString", "coordinates": [[127.0, 36.0, 10.0]]}
    assert (
        "at least 2"
        in expect(await gcs.viewer.post("/api/routes/import/geojson", json=short), 422)["detail"]
    )
    assert (
        await gcs.viewer.post(
            "/api/routes/import/plan",
            content=b"{not json",
            headers={"content-type": "application/json"},
        )
    ).status_code == 422
    assert (await gcs.anon.post("/api/routes/import/plan", json=QGC_PLAN)).status_code == 401


async def test_export_and_check_of_unsaved_points(gcs: Gcs) -> None:
    vehicle, _ = await gcs.create_vehicle(limits={"flight_time_s": 120})
    checked = expect(
        await gcs.viewer.post("/api/routes/check", json={"points": sample_points()}), 200
    )
    assert checked["round_trip_time_s"] is None and checked["length_m"] > 100
    too_long = await gcs.viewer.post(
        "/api/routes/check", json={"points": sample_points(), "vehicle_id": vehicle["id"]}
    )
    assert "round trip" in expect(too_long, 422)["detail"]
    plan = expect(
        await gcs.viewer.post("/api/routes/export/plan", json={"points": sample_points()}), 200
    )
    assert plan["mission"]["plannedHomePosition"] == [HOME["lat"], HOME["lon"], HOME["alt_amsl"]]
    geo = await gcs.viewer.post("/api/routes/export/geojson", json={"points": sample_points()})
    assert geo.headers["content-type"].startswith("application/geo+json")


async def test_track_exports_as_csv_and_geojson(gcs: Gcs) -> None:
    delivery = await gcs.create_delivery()
    t0 = datetime(2026, 5, 1, 9, 0, tzinfo=UTC)
    async with gcs.runtime.sessions() as session:
        for i in range(3):
            session.add(TrackPoint(delivery_id=delivery["id"], vehicle_id=delivery["vehicle_id"], ts=t0 + timedelta(seconds=i),
                                   lat=HOME["lat"] + i * 1e-5, lon=HOME["lon"], alt_amsl=72.0 + 5 * i, alt_rel=5.0 * i,
                                   speed_m_s=1.0 * i, battery_pct=99.0 - i, flight_mode="TAKEOFF"))  # fmt: skip
        await session.commit()
    response = await gcs.viewer.get(f"/api/deliveries/{delivery['id']}/track.csv")
    assert response.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(response.text)))
    assert [r["time_utc"] for r in rows] == [
        "2026-05-01T09:00:00+00:00",
        "2026-05-01T09:00:01+00:00",
        "2026-05-01T09:00:02+00:00",
    ]
    assert (
        rows[2]["alt_amsl_m"],
        rows[2]["alt_rel_m"],
        rows[2]["battery_v"],
        rows[2]["flight_mode"],
    ) == ("82.0", "10.0", "", "TAKEOFF")
    geo = expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}/track.geojson"), 200)
    [feature] = geo["features"]
    assert feature["geometry"]["type"] == "LineString" and feature["geometry"]["coordinates"][
        0
    ] == [HOME["lon"], HOME["lat"], 72.0]
    assert len(feature["properties"]["coordTimes"]) == 3
    empty = await gcs.create_delivery()
    assert (
        expect(await gcs.viewer.get(f"/api/deliveries/{empty['id']}/track.geojson"), 200)[
            "features"
        ]
        == []
    )
    assert (await gcs.viewer.get("/api/deliveries/4242/track.csv")).status_code == 404
