"""Opening the agent link: token, hello, protocol version; one live session per vehicle."""

from __future__ import annotations

import pytest
from websockets.asyncio.client import connect

from skydrop_contracts.enums import AgentState
from skydrop_contracts.link import (
    AGENT_LINK_PATH,
    CLOSE_FORBIDDEN,
    CLOSE_PROTOCOL,
    CLOSE_REPLACED,
    CLOSE_UNAUTHORIZED,
    PROTOCOL_VERSION,
    Hello,
    LinkError,
)
from tests.support.gcs import Gcs
from tests.support.gcs_client import expect

from .conftest import token_for
from .peers import FakeAgent

# The database is incidental to the protocol checks here.
pytestmark = pytest.mark.parametrize("database_url", ["sqlite"], indirect=True)


@pytest.mark.parametrize("token", [None, "garbage", "1.not-the-secret"])
async def test_bad_token_is_refused_with_4401(gcs: Gcs, base_url: str, token: str | None) -> None:
    await token_for(gcs)
    agent = await FakeAgent.connect(base_url, token, expect_welcome=False)
    error = await agent.expect(LinkError)
    assert error.code == "unauthorized"
    closed = await agent.wait_closed()
    assert closed.code == CLOSE_UNAUTHORIZED


async def test_disabled_vehicle_and_rotated_token_are_refused(gcs: Gcs, base_url: str) -> None:
    vehicle_id, token = await token_for(gcs)
    expect(await gcs.admin.patch(f"/api/vehicles/{vehicle_id}", json={"disabled": True}), 200)
    agent = await FakeAgent.connect(base_url, token, expect_welcome=False)
    assert (await agent.wait_closed()).code == CLOSE_UNAUTHORIZED

    other_id, old_token = await token_for(gcs)
    expect(await gcs.admin.post(f"/api/vehicles/{other_id}/token"), 200)
    agent = await FakeAgent.connect(base_url, old_token, expect_welcome=False)
    assert (await agent.wait_closed()).code == CLOSE_UNAUTHORIZED


async def test_welcome_names_the_vehicle_and_marks_it_online(gcs: Gcs, base_url: str) -> None:
    vehicle_id, token = await token_for(gcs)
    agent = await FakeAgent.connect(base_url, token)
    assert agent.welcome is not None
    assert (agent.welcome.vehicle_id, agent.welcome.protocol_version) == (
        vehicle_id,
        PROTOCOL_VERSION,
    )
    vehicle = expect(await gcs.viewer.get(f"/api/vehicles/{vehicle_id}"), 200)
    assert vehicle["status"] == "online"
    assert vehicle["agent_version"] == "fake-1"
    await agent.close()


async def test_protocol_mismatch_is_refused(gcs: Gcs, base_url: str) -> None:
    _, token = await token_for(gcs)
    hello = Hello(
        protocol_version=PROTOCOL_VERSION + 1, agent_version="future", state=AgentState.IDLE
    )
    agent = await FakeAgent.connect(base_url, token, hello, expect_welcome=False)
    error = await agent.expect(LinkError)
    assert error.code == "protocol_version"
    assert f"speaks link protocol {PROTOCOL_VERSION + 1}" in error.message
    assert (await agent.wait_closed()).code == CLOSE_PROTOCOL


async def test_first_message_must_be_hello(gcs: Gcs, base_url: str) -> None:
    _, token = await token_for(gcs)
    async with connect(
        base_url.replace("http://", "ws://") + AGENT_LINK_PATH,
        additional_headers={"Authorization": f"Bearer {token}"},
    ) as ws:
        await ws.send('{"type": "telemetry"}')
        reply = LinkError.model_validate_json(await ws.recv())
        assert reply.code == "bad_message" and "hello" in reply.message
        await ws.wait_closed()
        assert ws.close_code == CLOSE_PROTOCOL


async def test_a_new_connection_replaces_the_old(gcs: Gcs, base_url: str) -> None:
    vehicle_id, token = await token_for(gcs)
    first = await FakeAgent.connect(base_url, token)
    second = await FakeAgent.connect(base_url, token)
    assert (await first.wait_closed()).code == CLOSE_REPLACED
    # The vehicle stays online through the replacement: the new link holds it.
    await second.send(second.telemetry())
    vehicle = expect(await gcs.viewer.get(f"/api/vehicles/{vehicle_id}"), 200)
    assert vehicle["status"] == "online"
    await second.close()


async def test_rotating_the_token_or_disabling_ends_a_live_link(gcs: Gcs, base_url: str) -> None:
    vehicle_id, token = await token_for(gcs)
    agent = await FakeAgent.connect(base_url, token)
    expect(await gcs.admin.post(f"/api/vehicles/{vehicle_id}/token"), 200)
    assert (await agent.wait_closed()).code == CLOSE_UNAUTHORIZED

    other_id, other_token = await token_for(gcs)
    other = await FakeAgent.connect(base_url, other_token)
    expect(await gcs.admin.patch(f"/api/vehicles/{other_id}", json={"disabled": True}), 200)
    assert (await other.wait_closed()).code == CLOSE_FORBIDDEN
