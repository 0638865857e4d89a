"""QGroundControl .plan and GeoJSON: reading real-shaped files, writing files that read back the same."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_server.flightplan import geojson, qgc_plan
from gcs_server.flightplan.validation import RouteError
from skydrop_contracts.geo import GeoPoint

#: The shape QGroundControl 4.x saves: relative-altitude takeoff, waypoints (one AMSL) and land, NaN yaw as null.
QGC_PLAN: dict[str, Any] = json.loads(
    (Path(__file__).parent / "data" / "qgc_delivery.plan").read_text()
)


def test_reads_a_qgroundcontrol_plan_converting_relative_altitudes_to_amsl() -> None:
    points = qgc_plan.points_from_plan(QGC_PLAN)
    assert [(p.lat, p.lon, p.alt_amsl) for p in points] == [
        (36.3831, 127.3663, 72.0),  # plannedHomePosition: dp_1
        (36.3835, 127.3668, 102.0),  # 30 m relative to home at 72 m AMSL
        (36.3837, 127.3671, 95.0),  # frame 0: already AMSL
        (36.3838644, 127.3672495, 84.0),  # land, 12 m relative: the roof
    ]


def _with_item(change: dict[str, Any], index: int = 1) -> dict[str, Any]:
    plan = copy.deepcopy(QGC_PLAN)
    plan["mission"]["items"][index].update(change)
    return plan


@pytest.mark.parametrize(
    ("plan", "message"),
    [
        ({"fileType": "Mission"}, 'expected a JSON object with "fileType": "Plan"'),
        ([], '"fileType": "Plan"'),
        ({"fileType": "Plan", "mission": {}}, '"items" list'),
        (_with_item({"type": "ComplexItem", "complexItemType": "survey"}), "mission item 2: a survey cannot be a delivery route"),
        (_with_item({"frame": 10}), "mission item 2: terrain-relative altitude"),
        (_with_item({"frame": 1}), "mission item 2: frame 1 is not a global frame"),
        (_with_item({"command": 178}), r"mission item 2: command 178 \(change speed\) is not supported"),
        (_with_item({"command": 21}), "mission item 2: land must be the last item"),
        (_with_item({"command": 22}), "mission item 2: takeoff must be the first item"),
        (_with_item({"params": [0, 0, 0, None, None, 127.0, 30]}), r"mission item 2: latitude \(params\[4\]\) must be a finite number"),
        (_with_item({"params": [0, 0, 0, None, 95.0, 127.0, 30]}), "delivery point 2: not a valid lat/lon/alt_amsl"),
        (_with_item({"params": [1, 2]}), "params must be a list of 7 values"),
    ],
)  # fmt: skip
def test_plan_errors_say_what_and_where(plan: Any, message: str) -> None:
    with pytest.raises(RouteError, match=message):
        qgc_plan.points_from_plan(plan)


def test_plan_without_home_is_refused() -> None:
    plan = copy.deepcopy(QGC_PLAN)
    del plan["mission"]["plannedHomePosition"]
    with pytest.raises(RouteError, match="plannedHomePosition"):
        qgc_plan.points_from_plan(plan)


def test_exported_plan_is_qgroundcontrol_shaped_and_amsl() -> None:
    points = qgc_plan.points_from_plan(QGC_PLAN)
    plan = qgc_plan.plan_from_points(points, cruise_speed_m_s=10.0)
    mission = plan["mission"]
    assert plan["fileType"] == "Plan" and plan["version"] == 1 and mission["version"] == 2
    assert mission["plannedHomePosition"] == [36.3831, 127.3663, 72.0]
    assert [item["command"] for item in mission["items"]] == [22, 16, 16, 21]
    assert {item["frame"] for item in mission["items"]} == {0}
    assert all(
        len(item["params"]) == 7 and item["type"] == "SimpleItem" for item in mission["items"]
    )
    takeoff = mission["items"][0]
    assert takeoff["params"][4:] == [
        36.3831,
        127.3663,
        102.0,
    ]  # climbs at the start to dp_2's altitude
    assert mission["items"][-1]["params"][4:] == [36.3838644, 127.3672495, 84.0]
    json.dumps(plan, allow_nan=False)  # strict JSON: NaN yaw is written as null


coordinate = st.floats(-89.9, 89.9), st.floats(-179.9, 179.9), st.floats(-400, 4000)
routes = st.lists(
    st.builds(lambda a, o, h: GeoPoint(lat=a, lon=o, alt_amsl=h), *coordinate),
    min_size=2,
    max_size=12,
)


@settings(max_examples=150, deadline=None)
@given(routes)
def test_plan_and_geojson_round_trips_are_exact(points: list[GeoPoint]) -> None:
    plan = json.loads(json.dumps(qgc_plan.plan_from_points(points, cruise_speed_m_s=8.0)))
    assert qgc_plan.points_from_plan(plan) == points
    document = json.loads(json.dumps(geojson.route_feature_collection(points, {"delivery_id": 1})))
    assert geojson.points_from_geojson(document) == points


def test_geojson_positions_are_lon_lat_alt() -> None:
    document = {
        "type": "Feature",
        "geometry": {
            "type": "LineString",
            "coordinates": [[127.3663, 36.3831, 72.0], [127.3672, 36.3838, 84.0]],
        },
    }
    points = geojson.points_from_geojson(document)
    assert points[0] == GeoPoint(lat=36.3831, lon=127.3663, alt_amsl=72.0)


@pytest.mark.parametrize(
    ("document", "message"),
    [
        ({"type": "LineString", "coordinates": [[127.0, 36.0], [127.1, 36.1]]}, r"position 1: expected \[longitude, latitude, altitude AMSL\]"),
        ({"type": "FeatureCollection", "features": []}, "exactly one LineString .* found 0"),
        ({"type": "FeatureCollection", "features": [
            {"type": "Feature", "geometry": {"type": "LineString", "coordinates": [[1, 2, 3], [1, 3, 3]]}},
            {"type": "Feature", "geometry": {"type": "LineString", "coordinates": [[1, 2, 3], [1, 3, 3]]}}]}, "found 2"),
        ({"type": "Polygonal"}, "unknown GeoJSON type"),
        ({"type": "LineString", "coordinates": [[127.0, 95.0, 10.0], [127.1, 36.1, 10.0]]}, "position 1: not a valid"),
        ("not an object", "not a GeoJSON object"),
        ({"type": "FeatureCollection", "features": [{"type": "FeatureCollection", "features": []}]}, "must be a Feature"),
    ],
)  # fmt: skip
def test_geojson_errors(document: Any, message: str) -> None:
    with pytest.raises(RouteError, match=message):
        geojson.points_from_geojson(document)
