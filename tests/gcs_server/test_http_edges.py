"""The HTTP edges: body limit, malformed requests, JSON errors everywhere, health, UI config, races."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Awaitable, Callable

from sqlalchemy import func, select

from gcs_server.models import Delivery
from tests.support.gcs import Gcs
from tests.support.gcs_client import expect, sample_points


async def test_oversized_bodies_are_413_whether_declared_or_streamed(
    make_gcs: Callable[..., Awaitable[Gcs]],
) -> None:
    gcs = await make_gcs(max_body_bytes=2048)
    big = {
        "weight_kg": 1,
        "recipient_name": "a",
        "recipient_phone": "123",
        "recipient_address": "x" * 4000,
    }
    declared = await gcs.operator.post("/api/parcels", json=big)
    assert expect(declared, 413) == {"detail": "request body over 2048 bytes"}

    async def chunks() -> AsyncIterator[bytes]:
        for _ in range(5):
            yield b" " * 1000

    streamed = await gcs.operator.post(
        "/api/parcels", content=chunks(), headers={"content-type": "application/json"}
    )
    assert streamed.status_code == 413
    expect(await gcs.operator.post("/api/parcels", json={**big, "recipient_address": "short"}), 201)


async def test_malformed_requests_get_json_errors(gcs: Gcs) -> None:
    garbage = await gcs.operator.post(
        "/api/parcels", content=b"\xff\xfe{", headers={"content-type": "application/json"}
    )
    assert garbage.status_code == 400 and isinstance(garbage.json()["detail"], str)
    missing = expect(await gcs.operator.post("/api/parcels", json={}), 422)
    assert missing["detail"].startswith("body.") and len(missing["errors"]) >= 4
    assert expect(await gcs.anon.get("/api/nope"), 404) == {"detail": "no such endpoint: /api/nope"}
    assert (await gcs.operator.put("/api/parcels", json={})).status_code == 405


async def test_health_and_ui_config_need_no_login(gcs: Gcs) -> None:
    health = expect(await gcs.anon.get("/api/health"), 200)
    assert health["status"] == "ok" and health["database"] == "ok"
    config = expect(await gcs.anon.get("/api/config"), 200)
    assert (
        config["map_tile_url"] == ""
        and config["max_parcel_weight_kg"] == 5
        and config["max_height_above_start_m"] == 120
    )
    assert not any("password" in key or "database" in key for key in config)


async def test_answers_carry_security_headers(gcs: Gcs) -> None:
    for response in (await gcs.anon.get("/api/health"), await gcs.anon.get("/api/parcels")):
        assert response.headers["x-content-type-options"] == "nosniff"
        assert response.headers["x-frame-options"] == "DENY"


async def test_openapi_and_docs_are_served(gcs: Gcs) -> None:
    schema = expect(await gcs.anon.get("/openapi.json"), 200)
    assert {
        "/api/auth/login",
        "/api/deliveries/{delivery_id}/start",
        "/api/routes/import/plan",
    } <= set(schema["paths"])
    assert (await gcs.anon.get("/docs")).status_code == 200


async def test_two_deliveries_racing_for_one_parcel_store_one(gcs: Gcs) -> None:
    parcel = await gcs.create_parcel()
    vehicles = [(await gcs.create_vehicle())[0] for _ in range(4)]
    bodies = [
        {"parcel_id": parcel["id"], "vehicle_id": v["id"], "points": sample_points()}
        for v in vehicles
    ]
    answers = await asyncio.gather(
        *(gcs.operator.post("/api/deliveries", json=body) for body in bodies)
    )
    assert sorted(a.status_code for a in answers) == [201, 409, 409, 409]
    async with gcs.runtime.sessions() as session:
        assert await session.scalar(select(func.count()).select_from(Delivery)) == 1
