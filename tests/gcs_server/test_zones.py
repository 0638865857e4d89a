"""The zone resource: who may change it, the audit trail, refused outlines, .plan and GeoJSON files."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from tests.support.gcs import Gcs
from tests.support.gcs_client import expect

QGC_PLAN = json.loads((Path(__file__).parent / "data" / "qgc_delivery.plan").read_text())

#: A square about 40 m across, north-east of the home pad.
SQUARE = [
    {"lat": 36.38330, "lon": 127.36650},
    {"lat": 36.38330, "lon": 127.36695},
    {"lat": 36.38366, "lon": 127.36695},
    {"lat": 36.38366, "lon": 127.36650},
]


def zone_body(**fields: Any) -> dict[str, Any]:
    return {
        "name": "hospital helipad",
        "reason": "HEMS landing site",
        "geometry": {"type": "polygon", "vertices": SQUARE},
        "floor_amsl_m": 0.0,
        "ceiling_amsl_m": 300.0,
        **fields,
    }


async def test_operators_write_viewers_read_and_every_write_is_audited(gcs: Gcs) -> None:
    created = expect(await gcs.operator.post("/api/zones", json=zone_body()), 201)
    assert created["kind"] == "keep_out" and len(created["geometry"]["vertices"]) == 4
    listed = expect(await gcs.viewer.get("/api/zones"), 200)
    assert [z["id"] for z in listed["items"]] == [created["id"]]
    assert (await gcs.viewer.post("/api/zones", json=zone_body())).status_code == 403
    assert (await gcs.viewer.delete(f"/api/zones/{created['id']}")).status_code == 403
    assert (await gcs.anon.get("/api/zones")).status_code == 401

    circle = {"type": "circle", "center": SQUARE[0], "radius_m": 25.0}
    changed = expect(
        await gcs.operator.put(
            f"/api/zones/{created['id']}", json=zone_body(name="helipad", geometry=circle)
        ),
        200,
    )
    assert changed["name"] == "helipad" and changed["geometry"] == circle
    assert (await gcs.operator.delete(f"/api/zones/{created['id']}")).status_code == 204
    assert (await gcs.viewer.get(f"/api/zones/{created['id']}")).status_code == 404
    audit = expect(
        await gcs.admin.get(
            "/api/audit", params={"entity_type": "zone", "entity_id": str(created["id"])}
        ),
        200,
    )
    assert [e["action"] for e in reversed(audit["items"])] == [
        "zone.create",
        "zone.update",
        "zone.delete",
    ]


async def test_listing_filters_by_kind_and_active_window(gcs: Gcs) -> None:
    expect(await gcs.operator.post("/api/zones", json=zone_body()), 201)
    expect(
        await gcs.operator.post(
            "/api/zones",
            json=zone_body(
                name="event",
                kind="keep_in",
                active_from="2030-05-01T10:00:00Z",
                active_until="2030-05-01T12:00:00Z",
            ),
        ),
        201,
    )
    kinds = expect(await gcs.viewer.get("/api/zones", params={"kind": "keep_in"}), 200)
    assert [z["name"] for z in kinds["items"]] == ["event"]
    window = {"active_from": "2030-05-02T00:00:00Z", "active_to": "2030-05-03T00:00:00Z"}
    later = expect(await gcs.viewer.get("/api/zones", params=window), 200)
    assert [z["name"] for z in later["items"]] == ["hospital helipad"]


def refused_bodies() -> dict[str, dict[str, Any]]:
    """Zones the GCS refuses, each by a phrase of its 422."""
    bowtie = [SQUARE[0], SQUARE[2], SQUARE[1], SQUARE[3]]
    return {
        "Self-intersection": zone_body(geometry={"type": "polygon", "vertices": bowtie}),
        "must be below ceiling_amsl_m": zone_body(floor_amsl_m=120.0, ceiling_amsl_m=60.0),
        "greater than 0": zone_body(
            geometry={"type": "circle", "center": SQUARE[0], "radius_m": 0}
        ),
        "active_from must be before": zone_body(
            active_from="2030-01-02T00:00:00Z", active_until="2030-01-01T00:00:00Z"
        ),
    }


async def test_bad_outlines_are_422_naming_the_problem_and_store_nothing(gcs: Gcs) -> None:
    cases = {
        **refused_bodies(),
        "at most 500 are allowed": zone_body(
            geometry={
                "type": "polygon",
                "vertices": [
                    {"lat": 36.38 + 0.001 * (i % 2), "lon": 127.36 + 0.00001 * i}
                    for i in range(600)
                ][:300]
                + [{"lat": 36.383 - 0.00001 * i, "lon": 127.363} for i in range(300)],
            }
        ),
        "at least 3 distinct": zone_body(
            geometry={"type": "polygon", "vertices": [SQUARE[0], SQUARE[1], SQUARE[0]]}
        ),
    }
    for needle, body in cases.items():
        answer = expect(await gcs.operator.post("/api/zones", json=body), 422)
        assert needle in answer["detail"], (needle, answer["detail"])
    assert expect(await gcs.viewer.get("/api/zones"), 200)["total"] == 0


async def test_a_refused_change_is_4xx_and_changes_nothing(gcs: Gcs) -> None:
    created = expect(await gcs.operator.post("/api/zones", json=zone_body()), 201)
    url = f"/api/zones/{created['id']}"
    for needle, body in refused_bodies().items():
        answer = expect(await gcs.operator.put(url, json=body), 422)
        assert needle in answer["detail"], (needle, answer["detail"])
    assert (await gcs.viewer.put(url, json=zone_body(name="renamed"))).status_code == 403
    assert (await gcs.operator.put("/api/zones/999999", json=zone_body())).status_code == 404
    assert expect(await gcs.viewer.get(url), 200) == created
    audit = expect(
        await gcs.admin.get(
            "/api/audit", params={"entity_type": "zone", "entity_id": str(created["id"])}
        ),
        200,
    )
    assert [e["action"] for e in audit["items"]] == ["zone.create"]

    moved = [{**SQUARE[0], "lat": SQUARE[0]["lat"] - 0.0001}, *SQUARE[1:]]
    window = {"active_from": "2030-05-01T10:00:00Z", "active_until": "2030-05-01T12:00:00Z"}
    changed = expect(
        await gcs.admin.put(
            url,
            json=zone_body(
                reason="open day",
                ceiling_amsl_m=150.0,
                geometry={"type": "polygon", "vertices": moved},
                **window,
            ),
        ),
        200,
    )
    assert changed["ceiling_amsl_m"] == 150.0 and changed["reason"] == "open day"
    assert changed["geometry"]["vertices"] == moved
    assert changed["active_from"].startswith("2030-05-01T10:00:00")


def _fenced_plan() -> dict[str, Any]:
    return {
        **QGC_PLAN,
        "geoFence": {
            "version": 2,
            "polygons": [
                {
                    "version": 1,
                    "inclusion": True,
                    "polygon": [
                        [36.3820, 127.3650],
                        [36.3820, 127.3690],
                        [36.3850, 127.3690],
                        [36.3850, 127.3650],
                    ],
                }
            ],
            "circles": [
                {
                    "version": 1,
                    "inclusion": False,
                    "circle": {"center": [36.3826, 127.3685], "radius": 15.0},
                }
            ],
        },
    }


async def test_a_plan_with_mission_and_fence_imports_both_and_exports_back(gcs: Gcs) -> None:
    imported = expect(await gcs.operator.post("/api/zones/import/plan", json=_fenced_plan()), 201)
    assert [(z["kind"], z["geometry"]["type"]) for z in imported["zones"]] == [
        ("keep_in", "polygon"),
        ("keep_out", "circle"),
    ]
    assert [p["alt_amsl"] for p in imported["route"]["points"]] == [72.0, 102.0, 95.0, 84.0]
    exported = expect(await gcs.viewer.get("/api/zones/export/plan"), 200)
    assert exported["geoFence"] == _fenced_plan()["geoFence"]
    fence_only = expect(await gcs.operator.post("/api/zones/import/plan", json=exported), 201)
    assert fence_only["route"] is None
    assert [z["geometry"] for z in fence_only["zones"]] == [
        z["geometry"] for z in imported["zones"]
    ]


async def test_a_bad_fence_item_is_422_naming_it_and_stores_nothing(gcs: Gcs) -> None:
    plan = _fenced_plan()
    unknown = {**plan, "geoFence": {**plan["geoFence"], "corridors": []}}
    cases = {
        "geoFence: unknown item 'corridors'": unknown,
        "fence circle 1: the radius must be above 0 m": {
            **plan,
            "geoFence": {
                **plan["geoFence"],
                "circles": [
                    {
                        "version": 1,
                        "inclusion": False,
                        "circle": {"center": [36.38, 127.36], "radius": 0},
                    }
                ],
            },
        },
        "fence polygon 1: the polygon is not a simple outline": {
            **plan,
            "geoFence": {
                **plan["geoFence"],
                "polygons": [
                    {
                        "version": 1,
                        "inclusion": False,
                        "polygon": [
                            [36.380, 127.360],
                            [36.381, 127.361],
                            [36.380, 127.361],
                            [36.381, 127.360],
                        ],
                    }
                ],
            },
        },
    }
    for needle, body in cases.items():
        answer = expect(await gcs.operator.post("/api/zones/import/plan", json=body), 422)
        assert answer["detail"].startswith(needle), answer["detail"]
    assert expect(await gcs.viewer.get("/api/zones"), 200)["total"] == 0


async def test_geojson_obstacles_with_heights_import_and_export_back(gcs: Gcs) -> None:
    mast = {
        "type": "Feature",
        "geometry": {"type": "Point", "coordinates": [127.3668, 36.3834]},
        "properties": {"name": "mast", "radius_m": 3.0, "height_m": 40.0, "ground_amsl_m": 72.0},
    }
    building = {
        "type": "Feature",
        "geometry": {
            "type": "Polygon",
            "coordinates": [
                [[v["lon"], v["lat"]] for v in SQUARE] + [[SQUARE[0]["lon"], SQUARE[0]["lat"]]]
            ],
        },
        "properties": {"name": "depot", "height": 12.0, "ground_amsl_m": 72.0},
    }
    document = {"type": "FeatureCollection", "features": [mast, building]}
    imported = expect(await gcs.operator.post("/api/zones/import/geojson", json=document), 201)
    assert [(z["kind"], z["floor_amsl_m"], z["ceiling_amsl_m"]) for z in imported["zones"]] == [
        ("obstacle", 72.0, 112.0),
        ("obstacle", 72.0, 84.0),
    ]
    exported = expect(await gcs.viewer.get("/api/zones/export/geojson"), 200)
    again = expect(await gcs.operator.post("/api/zones/import/geojson", json=exported), 201)
    strip = ("id", "created_at", "updated_at")
    assert [{k: v for k, v in z.items() if k not in strip} for z in again["zones"]] == [
        {k: v for k, v in z.items() if k not in strip} for z in imported["zones"]
    ]
    no_ground = {**mast, "properties": {"name": "mast", "radius_m": 3.0, "height_m": 40.0}}
    answer = expect(
        await gcs.operator.post(
            "/api/zones/import/geojson",
            json={"type": "FeatureCollection", "features": [mast, no_ground]},
        ),
        422,
    )
    assert answer["detail"].startswith("feature 2: a height needs a numeric ground_amsl_m")
    assert expect(await gcs.viewer.get("/api/zones"), 200)["total"] == 4
