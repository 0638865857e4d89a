"""Every REST call the tests make to a GCS, in one client: the app in-process or a process.

``GcsClient`` is built over ``httpx.AsyncClient``s that share one base URL and, for the app
in-process (``tests/support/gcs.py``), its ASGI transport; for a ``skydrop-gcs`` process
(``tests/support/gcs_process.py``) they go over loopback HTTP. ``.anon`` carries no token;
``.admin``, ``.operator`` and ``.viewer`` are the clients the helpers act through, set by
whoever logs them in (against a process only the admin exists, and acts for all three).

Names say what a helper does: ``create_*`` posts a new resource, ``get_*`` reads one back,
``wait_*`` polls until something holds.
"""

from __future__ import annotations

import itertools
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx

from drone_agent.sim.world import DEFAULT_WORLD_PATH
from scripts.demo import example_route
from skydrop_contracts.geo import GeoPoint

from .processes import Process, wait_until

PASSWORD = "correct horse battery"

#: The default simulated world (drone_agent/sim/worlds/default.toml): home pad and roof marker.
HOME = {"lat": 36.38310, "lon": 127.36630, "alt_amsl": 72.0}
DESTINATION = {"lat": 36.3838644, "lon": 127.3672495, "alt_amsl": 84.0}


def sample_points() -> list[dict[str, float]]:
    """A valid three-point route: home pad, a waypoint 30 m up, the roof marker."""
    return [HOME, {"lat": 36.38350, "lon": 127.36680, "alt_amsl": 102.0}, DESTINATION]


def default_route(world_path: Path = DEFAULT_WORLD_PATH) -> list[GeoPoint]:
    """The demo's route: home pad → a waypoint at cruise height → the roof marker of the simulated world."""
    return example_route(world_path)


def expect(response: httpx.Response, status: int) -> Any:
    """The JSON body, after checking the status (with the body in the failure message)."""
    assert response.status_code == status, (
        f"{response.request.method} {response.request.url}: {response.status_code} {response.text}"
    )
    return response.json() if response.content else None


@dataclass
class Vehicle:
    """A registered vehicle, as an agent needs it (``System.start_agent``)."""

    id: int
    name: str
    token: str
    home: GeoPoint


class GcsClient:
    """The GCS's REST API as the tests use it."""

    admin: httpx.AsyncClient
    operator: httpx.AsyncClient
    viewer: httpx.AsyncClient

    def __init__(
        self,
        base_url: str,
        *,
        transport: httpx.AsyncBaseTransport | None = None,
        timeout: float = 15.0,
        watch: Sequence[Process] = (),
    ) -> None:
        self.base_url = base_url
        self._transport = transport
        self._timeout = timeout
        #: Processes whose death fails a ``wait_*`` at once (with their logs).
        self.watch = list(watch)
        self._clients: list[httpx.AsyncClient] = []
        self._names = itertools.count()
        #: Names made here carry it, so several GCSs can share one database (``make_gcs``).
        self._tag = uuid.uuid4().hex[:6]
        self.anon = self.new_client()

    def new_client(self, headers: dict[str, str] | None = None) -> httpx.AsyncClient:
        """An httpx client on this GCS, closed with it."""
        client = httpx.AsyncClient(
            transport=self._transport,
            base_url=self.base_url,
            headers=headers,
            timeout=self._timeout,
        )
        self._clients.append(client)
        return client

    def unique_name(self, prefix: str) -> str:
        """``prefix`` with a number and this client's tag."""
        return f"{prefix}{next(self._names)}-{self._tag}"

    async def close(self) -> None:
        for client in self._clients:
            await client.aclose()

    # ----------------------------------------------------------------- calls

    async def login(self, username: str, password: str = PASSWORD) -> httpx.AsyncClient:
        """A client holding the bearer token of a fresh login (and no cookie)."""
        body = expect(
            await self.anon.post(
                "/api/auth/login", json={"username": username, "password": password}
            ),
            200,
        )
        self.anon.cookies.clear()
        return self.new_client({"Authorization": f"Bearer {body['access_token']}"})

    async def call(
        self, method: str, path: str, *, client: httpx.AsyncClient | None = None, **kwargs: Any
    ) -> Any:
        """A request as ``client`` (the admin by default): the JSON body, or an AssertionError
        on a 4xx or 5xx."""
        r = await (client or self.admin).request(method, path, **kwargs)
        if r.status_code >= 400:
            raise AssertionError(f"{method} {path} → {r.status_code}: {r.text}")
        return r.json() if r.content else None

    # ----------------------------------------------------------------- vehicles

    async def create_vehicle(
        self, name: str | None = None, home: dict[str, float] = HOME, **fields: Any
    ) -> tuple[dict[str, Any], str]:
        """Register a vehicle as admin (a unique name unless given); returns its JSON and agent token."""
        body = {"name": name or self.unique_name("hexa-"), "home": home, **fields}
        registered = expect(await self.admin.post("/api/vehicles", json=body), 201)
        return registered["vehicle"], registered["token"]

    async def add_vehicle(self, name: str, home: GeoPoint | None = None) -> Vehicle:
        """Register a vehicle (at the simulated world's home pad unless given) for an agent."""
        home = home or GeoPoint(**HOME)
        vehicle, token = await self.create_vehicle(name, home.model_dump())
        return Vehicle(id=vehicle["id"], name=name, token=token, home=home)

    async def get_vehicle(self, vehicle_id: int) -> dict[str, Any]:
        return await self.call("GET", f"/api/vehicles/{vehicle_id}")

    async def wait_vehicle_online(self, vehicle_id: int, timeout_s: float = 60.0) -> None:
        async def online() -> bool:
            return (await self.get_vehicle(vehicle_id))["status"] == "online"

        await wait_until(f"vehicle {vehicle_id} online", online, timeout_s, self.watch)

    # ----------------------------------------------------------------- parcels and deliveries

    async def create_parcel(self, **fields: Any) -> dict[str, Any]:
        body = {
            "weight_kg": 1.5,
            "recipient_name": "Ji-woo Park",
            "recipient_phone": "+82 10 1234 5678",
            "recipient_address": "Hand-over facility, roof pad 1",
            **fields,
        }
        return expect(await self.operator.post("/api/parcels", json=body), 201)

    async def create_delivery(
        self, *, points: list[dict[str, float]] | None = None, **fields: Any
    ) -> dict[str, Any]:
        """A planned delivery (a new parcel and vehicle unless ids are given) on ``sample_points``."""
        if "parcel_id" not in fields:
            fields["parcel_id"] = (await self.create_parcel())["id"]
        if "vehicle_id" not in fields:
            fields["vehicle_id"] = (await self.create_vehicle())[0]["id"]
        body = {"points": points or sample_points(), **fields}
        return expect(await self.operator.post("/api/deliveries", json=body), 201)

    async def plan_delivery(
        self,
        vehicle_id: int,
        points: Sequence[GeoPoint] | None = None,
        weight_kg: float = 2.0,
        **landing: Any,
    ) -> dict[str, Any]:
        """A delivery for a flight: a new parcel on the demo's route (``default_route``) unless
        ``points`` are given; ``landing`` fields go in its landing settings."""
        route = list(points or default_route())
        extra = {"landing": landing} if landing else {}
        return await self.create_delivery(
            points=[p.model_dump() for p in route],
            parcel_id=(await self.create_parcel(weight_kg=weight_kg))["id"],
            vehicle_id=vehicle_id,
            **extra,
        )

    async def start_delivery(self, delivery_id: int) -> dict[str, Any]:
        return await self.call("POST", f"/api/deliveries/{delivery_id}/start", client=self.operator)

    async def command(self, delivery_id: int, action: str) -> dict[str, Any]:
        """An operator command (``hold``, ``resume``, ``return_home``, ``land``) on a delivery."""
        return await self.call(
            "POST",
            f"/api/deliveries/{delivery_id}/commands",
            json={"action": action},
            client=self.operator,
        )

    async def get_delivery(self, delivery_id: int) -> dict[str, Any]:
        return await self.call("GET", f"/api/deliveries/{delivery_id}")

    async def wait_delivery(
        self,
        delivery_id: int,
        predicate: Callable[[dict[str, Any]], bool],
        what: str,
        timeout_s: float,
        processes: Sequence[Process] = (),
    ) -> dict[str, Any]:
        """Poll the delivery until ``predicate`` holds; its last state and events on a timeout."""
        latest: dict[str, Any] = {}

        async def check() -> bool:
            nonlocal latest
            latest = await self.get_delivery(delivery_id)
            return predicate(latest)

        try:
            await wait_until(what, check, timeout_s, [*self.watch, *processes], interval_s=0.25)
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
