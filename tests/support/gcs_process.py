"""A real GCS as its own process (``skydrop-gcs serve``, started by ``System.start_gcs``) on
a free loopback port, with an admin logged in, and the REST calls the end-to-end tests make."""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx

from drone_agent.sim.world import DEFAULT_WORLD_PATH, World
from scripts.demo import example_route
from skydrop_contracts.geo import GeoPoint
from skydrop_contracts.link import AGENT_LINK_PATH

from .processes import Process, wait_until

ADMIN = "admin"


@dataclass
class Vehicle:
    id: int
    name: str
    token: str
    home: GeoPoint


@dataclass
class Gcs:
    """A running GCS (``skydrop-gcs serve``) with an admin session."""

    process: Process
    port: int
    database_url: str
    admin_password: str
    api: httpx.AsyncClient = field(init=False)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    @property
    def agent_link_url(self) -> str:
        return f"ws://127.0.0.1:{self.port}{AGENT_LINK_PATH}"

    async def wait_ready(self, timeout_s: float = 60.0) -> None:
        async def healthy() -> bool:
            try:
                async with httpx.AsyncClient(base_url=self.url, timeout=2.0) as c:
                    return (await c.get("/api/health")).status_code == 200
            except httpx.HTTPError:
                return False

        await wait_until("the GCS to answer /api/health", healthy, timeout_s, [self.process])

    async def login(self) -> None:
        async with httpx.AsyncClient(base_url=self.url, timeout=10.0) as c:
            r = await c.post(
                "/api/auth/login", json={"username": ADMIN, "password": self.admin_password}
            )
            r.raise_for_status()
            token = r.json()["access_token"]
        self.api = httpx.AsyncClient(
            base_url=self.url, timeout=15.0, headers={"Authorization": f"Bearer {token}"}
        )

    async def restart(self, downtime_s: float = 0.0) -> None:
        """Stop the server, optionally stay down, start it again on the same port and database."""
        await self.process.stop()
        await asyncio.sleep(downtime_s)
        self.process.start()
        await self.wait_ready()

    # ----------------------------------------------------------------- REST helpers

    async def call(self, method: str, path: str, **kwargs: Any) -> Any:
        r = await self.api.request(method, path, **kwargs)
        if r.status_code >= 400:
            raise AssertionError(f"{method} {path} → {r.status_code}: {r.text}")
        return r.json() if r.content else None

    async def add_vehicle(self, name: str, home: GeoPoint | None = None) -> Vehicle:
        home = home or World.load(DEFAULT_WORLD_PATH).origin
        body = await self.call(
            "POST", "/api/vehicles", json={"name": name, "home": home.model_dump()}
        )
        return Vehicle(id=body["vehicle"]["id"], name=name, token=body["token"], home=home)

    async def vehicle(self, vehicle_id: int) -> dict[str, Any]:
        return await self.call("GET", f"/api/vehicles/{vehicle_id}")

    async def wait_vehicle_online(self, vehicle_id: int, timeout_s: float = 60.0) -> None:
        async def online() -> bool:
            return (await self.vehicle(vehicle_id))["status"] == "online"

        await wait_until(f"vehicle {vehicle_id} online", online, timeout_s, [self.process])

    async def create_parcel(
        self, weight_kg: float = 2.0, recipient: str = "Ada Lovelace"
    ) -> dict[str, Any]:
        return await self.call(
            "POST",
            "/api/parcels",
            json={
                "weight_kg": weight_kg,
                "recipient_name": recipient,
                "recipient_phone": "+82 10 1234 5678",
                "recipient_address": "Hand-over facility, roof pad 1",
            },
        )

    async def plan_delivery(
        self,
        vehicle_id: int,
        points: Sequence[GeoPoint] | None = None,
        weight_kg: float = 2.0,
        **landing: Any,
    ) -> dict[str, Any]:
        parcel = await self.create_parcel(weight_kg)
        route = list(points or default_route())
        body: dict[str, Any] = {
            "parcel_id": parcel["id"],
            "vehicle_id": vehicle_id,
            "points": [p.model_dump() for p in route],
        }
        if landing:
            body["landing"] = landing
        return await self.call("POST", "/api/deliveries", json=body)

    async def start(self, delivery_id: int) -> dict[str, Any]:
        return await self.call("POST", f"/api/deliveries/{delivery_id}/start")

    async def command(self, delivery_id: int, action: str) -> dict[str, Any]:
        return await self.call(
            "POST", f"/api/deliveries/{delivery_id}/commands", json={"action": action}
        )

    async def delivery(self, delivery_id: int) -> dict[str, Any]:
        return await self.call("GET", f"/api/deliveries/{delivery_id}")

    async def wait_delivery(
        self,
        delivery_id: int,
        predicate: Callable[[dict[str, Any]], bool],
        what: str,
        timeout_s: float,
        processes: Sequence[Process] = (),
    ) -> dict[str, Any]:
        latest: dict[str, Any] = {}

        async def check() -> bool:
            nonlocal latest
            latest = await self.delivery(delivery_id)
            return predicate(latest)

        try:
            await wait_until(what, check, timeout_s, [self.process, *processes], interval_s=0.25)
        except TimeoutError as exc:
            state = latest.get("agent_state"), latest.get("status")
            events = [(e["seq"], e["kind"], e["message"]) for e in latest.get("events", [])][-15:]
            raise TimeoutError(f"{exc}\nlast state {state}\nlast events {events}") from None
        return latest

    async def wait_agent_state(
        self, delivery_id: int, state: str, timeout_s: float, processes: Sequence[Process] = ()
    ) -> dict[str, Any]:
        return await self.wait_delivery(
            delivery_id,
            lambda d: d.get("agent_state") == state,
            f"agent state {state}",
            timeout_s,
            processes,
        )


def default_route(world_path: Path = DEFAULT_WORLD_PATH) -> list[GeoPoint]:
    """The demo's route: home pad → a waypoint at cruise height → the roof marker of the simulated world."""
    return example_route(world_path)
