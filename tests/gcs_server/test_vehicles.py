"""Vehicles: registration with a token shown once, limits, token authentication for the agent link.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

from sqlalchemy import select

from gcs_server.models import Vehicle
from gcs_server.services.vehicles import authenticate_vehicle_token
from tests.support.gcs import Gcs
from tests.support.gcs_client import HOME, expect


async def test_register_returns_the_token_once_and_stores_only_its_hash(gcs: Gcs) -> None:
    vehicle, token = await gcs.create_vehicle(name="hexa-A", description="test bird")
    vehicle_id, _, secret = token.partition(".")
    assert vehicle_id == str(vehicle["id"]) and len(secret) >= 40
    assert vehicle["status"] == "offline" and vehicle["home"] == HOME
    # The paper's hexacopter is the default envelope.
    assert (
        vehicle["flight_time_s"] == 1260
        and vehicle["max_payload_kg"] == 5
        and vehicle["battery_reserve_pct"] == 20
    )
    detail = expect(await gcs.viewer.get(f"/api/vehicles/{vehicle['id']}"), 200)
    listing = expect(await gcs.viewer.get("/api/vehicles"), 200)
    assert "token" not in detail and "token_hash" not in detail
    assert secret not in str(listing)
    async with gcs.runtime.sessions() as session:
        stored = (await session.scalars(select(Vehicle.token_hash))).one()
    assert secret not in stored


async def test_agent_tokens_authenticate_only_their_enabled_vehicle(gcs: Gcs) -> None:
    vehicle, token = await gcs.create_vehicle()
    other, other_token = await gcs.create_vehicle()
    async with gcs.runtime.sessions() as session:
        found = await authenticate_vehicle_token(session, token)
        assert found is not None and found.id == vehicle["id"]
        vehicle_id, _, secret = token.partition(".")
        for forged in (
            f"{other['id']}.{secret}",
            f"{vehicle_id}.{secret}x",
            secret,
            "",
            "1.",
            ".x",
            "٣.abc",
            "99999.abc",
        ):
            assert await authenticate_vehicle_token(session, forged) is None, forged
    expect(await gcs.admin.patch(f"/api/vehicles/{vehicle['id']}", json={"disabled": True}), 200)
    async with gcs.runtime.sessions() as session:
        assert await authenticate_vehicle_token(session, token) is None
        assert await authenticate_vehicle_token(session, other_token) is not None


async def test_rotating_the_token_revokes_the_old_one(gcs: Gcs) -> None:
    vehicle, old = await gcs.create_vehicle()
    new = expect(await gcs.admin.post(f"/api/vehicles/{vehicle['id']}/token"), 200)["token"]
    async with gcs.runtime.sessions() as session:
        assert await authenticate_vehicle_token(session, old) is None
        assert await authenticate_vehicle_token(session, new) is not None


async def test_limits_names_and_roles(gcs: Gcs) -> None:
    vehicle, _ = await gcs.create_vehicle(
        name="Quad-1", limits={"flight_time_s": 900, "cruise_speed_m_s": 8}
    )
    assert (vehicle["flight_time_s"], vehicle["cruise_speed_m_s"], vehicle["climb_speed_m_s"]) == (
        900,
        8,
        2.5,
    )
    clash = await gcs.admin.post("/api/vehicles", json={"name": "quad-1", "home": HOME})
    assert expect(clash, 409)["detail"].startswith("a vehicle named 'quad-1' exists")
    moved = expect(
        await gcs.admin.patch(
            f"/api/vehicles/{vehicle['id']}", json={"home": {**HOME, "alt_amsl": 80.0}}
        ),
        200,
    )
    assert moved["home"]["alt_amsl"] == 80.0
    assert (
        await gcs.operator.post("/api/vehicles", json={"name": "x", "home": HOME})
    ).status_code == 403
    for bad in (
        {"name": "x", "home": {**HOME, "lat": 91}},
        {"name": "x", "home": HOME, "limits": {"flight_time_s": 0}},
        {"name": "", "home": HOME},
    ):
        expect(await gcs.admin.post("/api/vehicles", json=bad), 422)
    assert (await gcs.viewer.get("/api/vehicles/424242")).status_code == 404
