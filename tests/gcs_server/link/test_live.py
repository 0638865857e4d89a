"""The browser live stream: authentication, first state, fan-out, filters, presence and link health."""

from __future__ import annotations

import pytest

from skydrop_contracts.enums import AgentState as S
from skydrop_contracts.enums import EventKind as K
from skydrop_contracts.link import GcsAck
from skydrop_contracts.live import LIVE_CLOSE_UNAUTHORIZED, LIVE_FRAME
from tests.support.gcs import Gcs

from .conftest import started_delivery, token_for
from .peers import Browser, FakeAgent

# The database is incidental here (the stream is the hub's); presence, which is stored,
# runs on both backends in test_presence.py.
pytestmark = pytest.mark.parametrize("database_url", ["sqlite"], indirect=True)


def bearer(gcs: Gcs) -> str:
    return gcs.viewer.headers["Authorization"].split()[1]


async def browser(gcs: Gcs, base_url: str, query: str = "") -> Browser:
    joined = "&".join(part for part in (f"token={bearer(gcs)}", query) if part)
    return await Browser.connect(base_url, joined)


@pytest.mark.parametrize(
    ("query", "headers"),
    [
        ("", {}),
        ("token=not-a-session", {}),
        # The session cookie counts on a same-origin socket only.
        ("", {"Origin": "http://evil.example", "Cookie": "skydrop_session=PLACEHOLDER"}),
    ],
)
async def test_refused_without_a_login(
    gcs: Gcs, base_url: str, query: str, headers: dict[str, str]
) -> None:
    headers = {k: v.replace("PLACEHOLDER", bearer(gcs)) for k, v in headers.items()}
    refused = await Browser.connect(base_url, query, headers)
    closed = await refused.wait_closed()
    assert closed.code == LIVE_CLOSE_UNAUTHORIZED


async def test_same_origin_cookie_is_accepted(gcs: Gcs, base_url: str) -> None:
    host = base_url.removeprefix("http://")
    headers = {"Origin": base_url, "Host": host, "Cookie": f"skydrop_session={bearer(gcs)}"}
    accepted = await Browser.connect(base_url, "", headers)
    state = await accepted.expect("state")
    assert state["vehicles"] == [] and state["telemetry"] == []
    await accepted.close()


async def test_state_then_telemetry_in_order_with_receive_time(gcs: Gcs, base_url: str) -> None:
    vehicle_id, token = await token_for(gcs)
    early = await browser(gcs, base_url)
    await early.expect("state")
    agent = await FakeAgent.connect(base_url, token)
    first = agent.telemetry(battery_pct=88.0)
    await agent.send(first)
    await early.expect("telemetry", telemetry__seq=first.seq)
    late = await browser(gcs, base_url)
    state = await late.expect("state")
    assert [t["telemetry"]["seq"] for t in state["telemetry"]] == [first.seq]
    assert [v["vehicle_id"] for v in state["vehicles"]] == [vehicle_id]
    assert state["vehicles"][0]["status"] == "online"
    # A burst: each frame carries the vehicle's latest sample, so older ones of the same
    # tick are superseded, never reordered; the last one always arrives.
    sent = [agent.telemetry(alt_amsl_m=72.0 + i) for i in range(30)]
    for telemetry in sent:
        await agent.send(telemetry)
    by_seq = {t.seq: t for t in sent}
    for viewer in (early, late):
        last = await viewer.expect("telemetry", telemetry__seq=sent[-1].seq)
        got = [*viewer.received("telemetry"), last]  # what came before the last, then the last
        seqs = [g["telemetry"]["seq"] for g in got]
        assert seqs == sorted(set(seqs)) and set(seqs) <= set(by_seq)
        assert [g["telemetry"]["alt_amsl_m"] for g in got] == [by_seq[s].alt_amsl_m for s in seqs]
        assert all(g["vehicle_id"] == vehicle_id and g["received_at"] for g in got)
    # Every frame is a valid live frame (the contract the UI's types come from).
    LIVE_FRAME.validate_python([state, *got])
    for viewer in (early, late):
        await viewer.close()
    await agent.close()


async def test_vehicle_filter_and_subscribe(gcs: Gcs, base_url: str) -> None:
    one_id, one_token = await token_for(gcs)
    two_id, two_token = await token_for(gcs)
    one, two = (
        await FakeAgent.connect(base_url, one_token),
        await FakeAgent.connect(base_url, two_token),
    )
    watcher = await browser(gcs, base_url, f"vehicle_id={one_id}")
    await watcher.expect("state")
    marker_two = two.telemetry()
    await two.send(marker_two)
    marker_one = one.telemetry()
    await one.send(marker_one)
    await watcher.expect("telemetry", vehicle_id=one_id, telemetry__seq=marker_one.seq)
    assert not [t for t in watcher.received("telemetry") if t["vehicle_id"] == two_id]
    await watcher.subscribe([two_id])
    await watcher.expect("presence", vehicle_id=two_id)  # the presence beat of every second
    await one.send(one.telemetry())
    marker_two = two.telemetry()
    await two.send(marker_two)
    await watcher.expect("telemetry", vehicle_id=two_id, telemetry__seq=marker_two.seq)
    assert not [t for t in watcher.received("telemetry") if t["vehicle_id"] == one_id]
    await watcher.subscribe(None)
    await one.send(marker_one := one.telemetry())
    await watcher.expect("telemetry", vehicle_id=one_id, telemetry__seq=marker_one.seq)
    await watcher.close()
    await one.close()
    await two.close()


async def test_bad_subscribe_closes_with_a_reason(gcs: Gcs, base_url: str) -> None:
    watcher = await browser(gcs, base_url)
    await watcher.inbox.ws.send('{"type": "subscribe", "vehicle_ids": "all"}')
    closed = await watcher.wait_closed()
    assert closed.code == 1008 and "subscribe" in closed.reason


async def test_commands_events_and_deliveries_reach_browsers(gcs: Gcs, base_url: str) -> None:
    watcher = await browser(gcs, base_url)
    agent, delivery = await started_delivery(gcs, base_url)
    did = delivery["id"]
    await watcher.expect("delivery", delivery_id=did, status="starting")
    await watcher.expect("command", delivery_id=did, action="start", status="pending")
    await watcher.expect("command", delivery_id=did, action="start", status="succeeded")
    takeoff = agent.event(K.STATE_CHANGED, S.TAKEOFF, did, message="taking off")
    await agent.send(takeoff)
    event = await watcher.expect("event", event_id=takeoff.id)
    assert (event["kind"], event["state"], event["message"]) == (
        "state_changed",
        "takeoff",
        "taking off",
    )
    moved = await watcher.expect("delivery", delivery_id=did, status="in_flight")
    assert moved["parcel_status"] == "in_flight" and moved["agent_state"] == "takeoff"
    # A resent event is acked again but not announced twice.
    await agent.send(takeoff)
    await agent.expect(GcsAck, lambda ack: ack.ref_id == takeoff.id)
    await agent.expect(GcsAck, lambda ack: ack.ref_id == takeoff.id)
    assert not [e for e in watcher.received("event") if e["event_id"] == takeoff.id]
    await watcher.close()
    await agent.close()
