"""Malformed, oversized and unexpected frames are refused with a reason; the link goes on."""

from __future__ import annotations

import pytest

from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.link import MAX_MESSAGE_BYTES, PROTOCOL_VERSION, GcsAck, Hello, LinkError
from tests.support.gcs import Gcs

from .conftest import token_for
from .peers import FakeAgent

# The database is incidental to the protocol checks here.
pytestmark = pytest.mark.parametrize("database_url", ["sqlite"], indirect=True)


@pytest.mark.parametrize(
    ("frame", "code", "ref_id", "says"),
    [
        ("not json at all", "bad_message", None, "invalid message"),
        ('{"type": "launch_missiles", "id": "x1"}', "bad_message", "x1", "type"),
        ('{"type": "telemetry", "id": "t1", "seq": 1, "state": "idle"}', "bad_message", "t1", "autopilot_connected"),
        ('{"type": "telemetry", "id": "t2", "seq": 1, "state": "idle", "autopilot_connected": true, "lat_deg": NaN}',
         "bad_message", None, "invalid message"),
        ("x" * (MAX_MESSAGE_BYTES + 1), "too_large", None, "exceeds"),
        (Hello(protocol_version=PROTOCOL_VERSION, agent_version="again", state=AgentState.IDLE).model_dump_json(),
         "bad_message", None, "hello was already received"),
    ],
)  # fmt: skip
async def test_refused_and_the_link_lives_on(
    gcs: Gcs, base_url: str, frame: str, code: str, ref_id: str | None, says: str
) -> None:
    _, token = await token_for(gcs)
    agent = await FakeAgent.connect(base_url, token)
    await agent.send_raw(frame)
    error = await agent.expect(LinkError)
    assert error.code == code and says in error.message
    if ref_id is not None:
        assert error.ref_id == ref_id
    event = agent.event(EventKind.WARNING, AgentState.IDLE, None, message="still here")
    await agent.send(event)
    await agent.expect(GcsAck, lambda ack: ack.ref_id == event.id)
    await agent.close()


async def test_binary_frames_are_read_as_utf8_json(gcs: Gcs, base_url: str) -> None:
    _, token = await token_for(gcs)
    agent = await FakeAgent.connect(base_url, token)
    event = agent.event(EventKind.WARNING, AgentState.IDLE, None)
    await agent.inbox.ws.send(event.model_dump_json().encode())
    await agent.expect(GcsAck, lambda ack: ack.ref_id == event.id)
    await agent.inbox.ws.send(b"\xff\xfe not utf-8")
    assert "UTF-8" in (await agent.expect(LinkError)).message
    await agent.close()
