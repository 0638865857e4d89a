"""A real GCS as its own process (``skydrop-gcs serve``, started by ``System.start_gcs``) on
a free loopback port: its lifecycle here, its REST calls in ``.api`` (a ``GcsClient`` with
the admin logged in)."""

from __future__ import annotations

import asyncio
from dataclasses import dataclass, field

import httpx

from skydrop_contracts.link import AGENT_LINK_PATH

from .gcs_client import GcsClient
from .processes import Process, wait_until

ADMIN = "admin"


@dataclass
class GcsProcess:
    """A running GCS (``skydrop-gcs serve``) and a client of it that acts as the admin."""

    process: Process
    port: int
    database_url: str
    admin_password: str
    api: GcsClient = field(init=False)

    def __post_init__(self) -> None:
        self.api = GcsClient(self.url, watch=[self.process])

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
        """Log the admin in; only the admin exists, so it does the operator's and viewer's part."""
        self.api.admin = await self.api.login(ADMIN, self.admin_password)
        self.api.operator = self.api.viewer = self.api.admin

    async def restart(self, downtime_s: float = 0.0) -> None:
        """Stop the server, optionally stay down, start it again on the same port and database."""
        await self.process.stop()
        await asyncio.sleep(downtime_s)
        self.process.start()
        await self.wait_ready()

    async def close(self) -> None:
        await self.api.close()
