"""The agent's link client against a tiny in-test WebSocket server speaking the real protocol."""

from __future__ import annotations

import asyncio
import contextlib
import json
from collections.abc import AsyncIterator, Awaitable, Callable
from pathlib import Path
from typing import Any

import pytest
from websockets.asyncio.server import ServerConnection, serve

from drone_agent.config import LinkSettings
from drone_agent.link import Backoff, GcsLink
from drone_agent.outbox import Outbox
from skydrop_contracts.enums import AgentState, CommandAction, EventKind
from skydrop_contracts.link import (
    CLOSE_UNAUTHORIZED,
    MAX_MESSAGE_BYTES,
    PROTOCOL_VERSION,
    AssignDelivery,
    Command,
    CommandResult,
    GcsAck,
    Hello,
    LinkError,
    RequestSnapshot,
    Snapshot,
    Telemetry,
    UpdateFence,
    Welcome,
    encode,
    parse_agent_message,
)

TOKEN = "vehicle-secret"
FAST = LinkSettings(
    reconnect_min_s=0.05,
    reconnect_max_s=0.2,
    ping_interval_s=0.1,
    ping_timeout_s=2,
    hello_timeout_s=2,
    event_resend_s=0.5,
)


class Handler:
    def __init__(self) -> None:
        self.commands: list[Command] = []
        self.assigned: list[AssignDelivery] = []
        self.fences: list[UpdateFence] = []
        self.changes: list[tuple[bool, float | None]] = []
        self.order: list[str] = []

    async def hello(self) -> Hello:
        return Hello(
            protocol_version=PROTOCOL_VERSION,
            agent_version="t",
            state=AgentState.ENROUTE,
            delivery_id=5,
            applied_command_ids=["old"],
        )

    async def on_assign(self, message: AssignDelivery) -> None:
        await asyncio.sleep(0.2)  # planning and uploading take a while
        self.assigned.append(message)
        self.order.append("assign")

    async def on_fence(self, message: UpdateFence) -> None:
        self.fences.append(message)
        self.order.append("fence")

    async def on_command(self, message: Command) -> CommandResult:
        self.commands.append(message)
        self.order.append("command")
        return CommandResult(
            command_id=message.command_id, ok=True, message="done", state=AgentState.HOLD
        )

    async def on_snapshot_request(self, message: RequestSnapshot) -> Snapshot | None:
        return Snapshot(jpeg_base64="AAAA", width=2, height=2)

    async def on_link_change(self, up: bool, down_s: float | None) -> None:
        self.changes.append((up, down_s))


Session = Callable[[ServerConnection, Hello], Awaitable[None]]


class Gcs:
    """A minimal GCS: checks the token and the hello, then runs the test's session."""

    def __init__(self) -> None:
        self.session: Session = self.ack_everything
        self.hellos: list[Hello] = []
        self.received: list[Any] = []
        self.connections = 0
        self.url = ""

    async def handle(self, ws: ServerConnection) -> None:
        self.connections += 1
        if ws.request is None or ws.request.headers.get("Authorization") != f"Bearer {TOKEN}":
            await ws.send(encode(LinkError(code="unauthorized", message="bad token")))
            await ws.close(CLOSE_UNAUTHORIZED, "unauthorized")
            return
        hello = parse_agent_message(await ws.recv())
        assert isinstance(hello, Hello)
        self.hellos.append(hello)
        await ws.send(
            encode(Welcome(protocol_version=PROTOCOL_VERSION, vehicle_id=1, vehicle_name="v1"))
        )
        with contextlib.suppress(Exception):
            await self.session(ws, hello)

    async def ack_everything(self, ws: ServerConnection, hello: Hello) -> None:
        async for raw in ws:
            msg = parse_agent_message(raw)
            self.received.append(msg)
            if msg.type in ("event", "snapshot"):
                await ws.send(encode(GcsAck(ref_id=msg.id)))


@pytest.fixture
async def gcs() -> AsyncIterator[Gcs]:
    g = Gcs()
    async with serve(g.handle, "127.0.0.1", 0, max_size=None) as server:
        port = server.sockets[0].getsockname()[1]
        g.url = f"ws://127.0.0.1:{port}/api/agent/link"
        yield g


@pytest.fixture
async def outbox(tmp_path: Path) -> AsyncIterator[Outbox]:
    box = await Outbox.open(tmp_path / "o.sqlite3")
    yield box
    await box.close()


@contextlib.asynccontextmanager
async def running(link: GcsLink) -> AsyncIterator[GcsLink]:
    task = asyncio.create_task(link.run())
    try:
        yield link
    finally:
        task.cancel()
        async with asyncio.timeout(5):  # a link that ignores its cancellation fails, not hangs
            with contextlib.suppress(asyncio.CancelledError):
                await task


async def until(predicate: Callable[[], bool], timeout_s: float = 5.0) -> None:
    async with asyncio.timeout(timeout_s):
        while not predicate():  # noqa: ASYNC110 - polling a system under test
            await asyncio.sleep(0.01)


async def add_events(outbox: Outbox, n: int) -> list[str]:
    return [
        (await outbox.add_event(EventKind.WARNING, AgentState.ENROUTE, 5, f"e{i}", {})).id
        for i in range(n)
    ]


async def test_hello_states_the_agent_and_pending_events_are_sent_and_acked(
    gcs: Gcs, outbox: Outbox
) -> None:
    ids = await add_events(outbox, 3)
    handler = Handler()
    async with running(GcsLink(gcs.url, TOKEN, FAST, outbox, handler)) as link:
        await until(lambda: link.connected)
        await until(lambda: len(gcs.received) >= 3)
        await until(lambda: link.latency_ms() is not None)
        await until_empty(outbox)  # every event acked by the GCS leaves the outbox
    hello = gcs.hellos[0]
    assert (hello.protocol_version, hello.state, hello.delivery_id, hello.applied_command_ids) == (
        PROTOCOL_VERSION,
        AgentState.ENROUTE,
        5,
        ["old"],
    )
    assert [m.id for m in gcs.received if m.type == "event"] == ids
    assert handler.changes[0][0] is True


async def until_empty(outbox: Outbox) -> bool:
    async with asyncio.timeout(5):
        while await outbox.pending_count():  # noqa: ASYNC110
            await asyncio.sleep(0.01)
    return True


async def test_unacked_events_are_sent_again_after_a_reconnect(gcs: Gcs, outbox: Outbox) -> None:
    ids = await add_events(outbox, 2)

    async def drop_first(ws: ServerConnection, hello: Hello) -> None:
        if gcs.connections == 1:
            for _ in ids:
                gcs.received.append(parse_agent_message(await ws.recv()))
            await ws.close()  # link lost before any ack
            return
        await gcs.ack_everything(ws, hello)

    gcs.session = drop_first
    handler = Handler()
    async with running(GcsLink(gcs.url, TOKEN, FAST, outbox, handler)):
        await until(lambda: gcs.connections >= 2)
        await until_empty(outbox)
    sent = [m.id for m in gcs.received if m.type == "event"]
    assert sent[:2] == ids and sorted(set(sent)) == sorted(ids)
    ups = [c for c in handler.changes if c[0]]
    assert len(ups) == 2 and ups[1][1] is not None  # the second "up" knows how long it was down


async def test_commands_get_results_and_assignments_are_acked(gcs: Gcs, outbox: Outbox) -> None:
    replies: list[Any] = []
    assign = AssignDelivery(
        delivery_id=5,
        points=[{"lat": 1, "lon": 1, "alt_amsl": 1}, {"lat": 1.001, "lon": 1, "alt_amsl": 1}],
        parcel={"parcel_id": 1, "tracking_code": "T", "weight_kg": 1},
    )

    fence = UpdateFence(delivery_id=5, fence=[], revision=1)

    async def talk(ws: ServerConnection, hello: Hello) -> None:
        await ws.send(encode(assign))
        await ws.send(encode(fence))
        await ws.send(encode(Command(command_id="c1", delivery_id=5, action=CommandAction.HOLD)))
        await ws.send(encode(RequestSnapshot()))
        async for raw in ws:
            replies.append(parse_agent_message(raw))

    gcs.session = talk
    handler = Handler()
    async with running(GcsLink(gcs.url, TOKEN, FAST, outbox, handler)):
        await until(lambda: {r.type for r in replies} >= {"ack", "command_result", "snapshot"})
    assert handler.assigned[0].delivery_id == 5
    # The start that follows an assignment waits for it; a fence update keeps its place too.
    assert handler.order == ["assign", "fence", "command"]
    assert handler.fences == [fence]
    acks = [r.ref_id for r in replies if r.type == "ack"]
    assert acks[:2] == [assign.id, fence.id]
    result = next(r for r in replies if r.type == "command_result")
    assert result.command_id == "c1" and result.ok


async def test_malformed_unknown_and_oversized_frames_are_dropped_and_the_link_stays_up(
    gcs: Gcs, outbox: Outbox
) -> None:
    replies: list[Any] = []

    async def abuse(ws: ServerConnection, hello: Hello) -> None:
        await ws.send("{not json")
        await ws.send(json.dumps({"type": "launch_missiles", "id": "x"}))
        await ws.send(
            json.dumps({"type": "command", "id": "y", "command_id": "c", "action": "self_destruct"})
        )
        await ws.send("x" * (MAX_MESSAGE_BYTES + 1))
        await ws.send(b"\xff\xfe")
        await ws.send(encode(Command(command_id="after", action=CommandAction.HOLD)))
        async for raw in ws:
            replies.append(parse_agent_message(raw))

    gcs.session = abuse
    handler = Handler()
    async with running(GcsLink(gcs.url, TOKEN, FAST, outbox, handler)) as link:
        await until(lambda: any(r.type == "command_result" for r in replies))
        assert link.dropped_frames == 5
        assert gcs.connections == 1
    assert [c.command_id for c in handler.commands] == ["after"]


async def test_a_refused_token_backs_off_instead_of_hammering(gcs: Gcs, outbox: Outbox) -> None:
    slow = FAST.model_copy(update={"reconnect_max_s": 1.0})
    async with running(GcsLink(gcs.url, "wrong", slow, outbox, Handler())) as link:
        await asyncio.sleep(1.2)
        assert not link.connected
    assert 1 <= gcs.connections <= 3  # without backoff it would be dozens


async def test_down_time_is_measured_while_the_gcs_is_unreachable(outbox: Outbox) -> None:
    link = GcsLink("ws://127.0.0.1:9/api/agent/link", TOKEN, FAST, outbox, Handler())
    async with running(link):
        await asyncio.sleep(0.3)
        down = link.down_for_s()
        assert down is not None and down >= 0.25
        telemetry = Telemetry(seq=1, state=AgentState.IDLE, autopilot_connected=True)
        assert not await link.send_telemetry(telemetry)  # live data is dropped, never queued


def test_backoff_grows_to_its_cap_with_jitter_and_starts_afresh() -> None:
    backoff = Backoff(0.5, 5.0, jitter=lambda: 1.0)
    assert [backoff.next_s() for _ in range(6)] == [0.5, 1.0, 2.0, 4.0, 5.0, 5.0]
    backoff.reset()
    assert backoff.next_s() == 0.5
    low = Backoff(0.5, 5.0, jitter=lambda: 0.0)
    assert low.next_s() == 0.25  # never below half: many agents do not redial in step
    backoff.longest()
    assert backoff.next_s() == 5.0


async def crash(ws: ServerConnection, hello: Hello) -> None:
    await ws.close(1011, "GCS restarting")  # an abnormal end, as a restart or crash gives


async def test_a_link_that_came_up_redials_at_once_however_it_ended(
    gcs: Gcs, outbox: Outbox
) -> None:
    gcs.session = crash
    slow = FAST.model_copy(update={"reconnect_min_s": 0.05, "reconnect_max_s": 30.0})
    link = GcsLink(gcs.url, TOKEN, slow, outbox, Handler())
    async with running(link):
        await until(lambda: gcs.connections >= 5, timeout_s=10)
        # Each redial starts the backoff afresh: never the 30 s an ever-growing count would reach.
        assert link.backoff.attempt <= 1


async def test_the_link_stops_when_cancelled_at_any_moment_of_a_redial(
    gcs: Gcs, outbox: Outbox
) -> None:
    # Python 3.11's asyncio.wait_for loses a cancellation that lands as the awaited
    # welcome arrives: the agent would never shut down (and this suite once hung on it).
    gcs.session = crash
    fast = FAST.model_copy(update={"reconnect_min_s": 0.002, "reconnect_max_s": 0.004})
    for attempt in range(60):
        link = GcsLink(gcs.url, TOKEN, fast, outbox, Handler())
        task = asyncio.create_task(link.run())
        await asyncio.sleep(0.02 + 0.0007 * attempt)  # sweeps the cancel across the handshake
        task.cancel()
        async with asyncio.timeout(3):
            with contextlib.suppress(asyncio.CancelledError):
                await task
        assert task.cancelled(), f"attempt {attempt}: the link swallowed its cancellation"
