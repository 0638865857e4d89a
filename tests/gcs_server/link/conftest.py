"""Fixtures of the GCS link tests: hubs of both kinds, a GCS on a real socket, peers.

A GCS on both database backends with the link's timers shortened, served by uvicorn on
a free loopback port (``base_url``).
"""

from __future__ import annotations

import uuid
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import AsyncExitStack
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

import pytest

from gcs_server.config import Settings
from gcs_server.hub.base import Hub
from gcs_server.hub.inprocess import InProcessHub
from gcs_server.hub.redis import RedisHub
from skydrop_contracts.enums import AgentState, CommandAction
from skydrop_contracts.link import AssignDelivery, Command, CommandResult
from tests.conftest import settings_for
from tests.support.gcs import Gcs, serve, start_gcs
from tests.support.gcs_client import expect
from tests.support.services import redis_url, service_missing, tcp_reachable

from .peers import FakeAgent

#: Link timers short enough for tests to watch them fire.
FAST_LINK = {"command_timeout_s": 1.0, "telemetry_stale_s": 0.4, "telemetry_offline_s": 1.2}


def require_redis() -> str:
    url = redis_url()
    parsed = urlparse(url)
    if not tcp_reachable(parsed.hostname or "127.0.0.1", parsed.port or 6379):
        service_missing(f"Redis not reachable at {url}")
    return url


@pytest.fixture
def redis_prefix() -> str:
    """A Redis channel prefix of this test alone, so parallel runs never hear each other."""
    return f"skydrop-test-{uuid.uuid4().hex[:12]}:"


@pytest.fixture
async def make_hub(redis_prefix: str) -> AsyncIterator[Callable[[str], Hub]]:
    """Build hubs of a kind ("inprocess" or "redis"); all are closed at the end."""
    hubs: list[Hub] = []

    def make(kind: str) -> Hub:
        hub: Hub = (
            InProcessHub() if kind == "inprocess" else RedisHub(require_redis(), redis_prefix)
        )
        hubs.append(hub)
        return hub

    yield make
    for hub in hubs:
        await hub.aclose()


@pytest.fixture(params=["inprocess", pytest.param("redis", marks=pytest.mark.redis)])
async def hub(request: pytest.FixtureRequest, make_hub: Callable[[str], Hub]) -> Hub:
    started = make_hub(request.param)
    await started.start()
    return started


@pytest.fixture
def gcs_settings(database_url: str, tmp_path: Path) -> Settings:
    return settings_for(database_url, tmp_path, **FAST_LINK)


@pytest.fixture
async def gcs(gcs_settings: Settings) -> AsyncIterator[Gcs]:
    """The GCS with its own dispatcher: the link is the subject here, so not the recording
    dispatcher of the ``gcs`` fixture in tests/gcs_server/conftest.py."""
    async with start_gcs(gcs_settings) as started:
        yield started


@pytest.fixture
async def base_url(gcs: Gcs) -> AsyncIterator[str]:
    """The ``gcs`` app behind uvicorn: agents and browsers need a real socket."""
    async with serve(gcs.app, lifespan="off") as url:
        yield url


@pytest.fixture
async def make_served(
    make_gcs: Callable[..., Awaitable[Gcs]],
) -> AsyncIterator[Callable[..., Awaitable[tuple[Gcs, str]]]]:
    """Another GCS process on the same database (its own runtime and hub), served on its own socket."""
    async with AsyncExitStack() as stack:

        async def make(**overrides: Any) -> tuple[Gcs, str]:
            other = await make_gcs(**{**FAST_LINK, **overrides})
            return other, await stack.enter_async_context(serve(other.app, lifespan="off"))

        yield make


async def token_for(gcs: Gcs, **fields: Any) -> tuple[int, str]:
    vehicle, token = await gcs.create_vehicle(**fields)
    return int(vehicle["id"]), token


async def started_delivery(gcs: Gcs, base_url: str) -> tuple[FakeAgent, dict[str, Any]]:
    """A connected fake agent whose delivery was started (assignment and start received, start acked)."""
    vehicle_id, token = await token_for(gcs)
    delivery = await gcs.create_delivery(vehicle_id=vehicle_id)
    agent = await FakeAgent.connect(base_url, token)
    expect(await gcs.operator.post(f"/api/deliveries/{delivery['id']}/start"), 202)
    assignment = await agent.expect(AssignDelivery)
    assert assignment.delivery_id == delivery["id"]
    start = await agent.expect(Command)
    assert start.action is CommandAction.START
    await agent.send(CommandResult(command_id=start.command_id, ok=True, state=AgentState.READY))
    return agent, delivery
