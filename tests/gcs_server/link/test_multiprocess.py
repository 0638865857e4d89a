"""Several GCS processes on one database and one Redis: shared telemetry, routed commands, one link."""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import subprocess
import sys
from collections.abc import AsyncIterator, Awaitable, Callable
from pathlib import Path

import pytest

from skydrop_contracts.enums import AgentState, CommandAction, EventKind
from skydrop_contracts.link import CLOSE_REPLACED, Command, CommandResult, RequestSnapshot
from tests.support.gcs import Gcs
from tests.support.gcs_client import expect
from tests.support.services import free_port, tcp_reachable

from .conftest import FAST_LINK, require_redis, started_delivery, token_for
from .peers import Browser, FakeAgent
from .test_commands import _status_is, eventually, issue
from .test_live import bearer

pytestmark = pytest.mark.redis

Served = Callable[..., Awaitable[tuple[Gcs, str]]]


async def test_two_processes_share_telemetry_and_route_commands(
    make_served: Served, redis_prefix: str
) -> None:
    # A command timeout well above a loaded machine's hiccups: this test is about routing.
    shared = {"redis_url": require_redis(), "redis_prefix": redis_prefix, "command_timeout_s": 10.0}
    one, one_url = await make_served(**shared)
    two, two_url = await make_served(**shared)
    agent, delivery = await started_delivery(
        one, one_url
    )  # the agent's link is held by process one
    vid, did = delivery["vehicle_id"], delivery["id"]

    watcher = await Browser.connect(
        two_url, f"token={bearer(two)}"
    )  # the browser is on process two
    marker = agent.telemetry(delivery_id=did, state=AgentState.ENROUTE)
    await agent.send(marker)
    got = await watcher.expect("telemetry", vehicle_id=vid, telemetry__seq=marker.seq)
    assert got["telemetry"]["id"] == marker.id

    # An operator on process two commands the vehicle whose link process one holds.
    hold_id = await issue(two, did, "hold")
    hold = await agent.expect(Command, lambda c: c.command_id == hold_id)
    assert hold.action is CommandAction.HOLD
    await agent.send(CommandResult(command_id=hold_id, ok=True, state=AgentState.HOLD))
    await watcher.expect("command", command_id=hold_id, status="succeeded")
    assert await _status_is(two, did, hold_id, "succeeded")
    expect(await two.operator.post(f"/api/vehicles/{vid}/snapshot"), 202)
    await agent.expect(RequestSnapshot)

    # The agent reconnects to process two: process one drops its old session.
    moved = await FakeAgent.connect(two_url, agent.token)
    assert (await agent.wait_closed()).code == CLOSE_REPLACED
    land_id = await issue(one, did, "land")
    await moved.expect(Command, lambda c: c.command_id == land_id)
    await moved.send(CommandResult(command_id=land_id, ok=True, state=AgentState.EMERGENCY_LANDING))
    await eventually(lambda: _status_is(one, did, land_id, "succeeded"))

    # Process one no longer holds the link yet reads the vehicle as online from the one
    # process two keeps (telemetry flows: with none, 0.4 s of silence is honestly stale).
    async def pump() -> None:
        while True:
            await moved.send(moved.telemetry(delivery_id=did, state=AgentState.EMERGENCY_LANDING))
            await asyncio.sleep(0.1)

    async def online_on_one() -> bool:
        found = expect(await one.viewer.get(f"/api/vehicles/{vid}"), 200)
        return found["status"] == "online"

    pumping = asyncio.create_task(pump())
    try:
        await eventually(online_on_one)
    finally:
        pumping.cancel()
    await watcher.close()
    await moved.close()


async def test_a_burst_crosses_processes_as_the_latest_telemetry_and_every_event(
    make_served: Served, redis_prefix: str
) -> None:
    shared = {"redis_url": require_redis(), "redis_prefix": redis_prefix}
    one, one_url = await make_served(**shared)
    two, two_url = await make_served(**shared)
    vehicle_ids, agents = [], []
    for _ in range(3):
        vehicle_id, token = await token_for(one)
        vehicle_ids.append(vehicle_id)
        agents.append(await FakeAgent.connect(one_url, token))
    watcher = await Browser.connect(two_url, f"token={bearer(two)}")
    await watcher.expect("state")
    sent_events = []
    for burst in range(1, 31):  # faster than a tick: most samples are superseded on the way
        for agent in agents:
            await agent.send(agent.telemetry(alt_amsl_m=72.0 + burst))
        if burst % 5 == 0:
            sent_events.append(agents[burst % 3].event(EventKind.WARNING, AgentState.IDLE, None))
            await agents[burst % 3].send(sent_events[-1])
    seqs: dict[int, list[int]] = {vid: [] for vid in vehicle_ids}
    for vid in vehicle_ids:  # each vehicle's last sample arrives, whatever came before it
        last = await watcher.expect("telemetry", vehicle_id=vid, telemetry__seq=30)
        assert last["telemetry"]["alt_amsl_m"] == 102.0
        seqs[vid] = [
            m["telemetry"]["seq"] for m in watcher.received("telemetry") if m["vehicle_id"] == vid
        ]
        assert (
            seqs[vid] == sorted(set(seqs[vid])) and 30 not in seqs[vid]
        )  # never stale, never twice
    for event in sent_events:  # every event arrives, once
        await watcher.expect("event", event_id=event.id)
    assert not [
        e for e in watcher.received("event") if e["event_id"] in {x.id for x in sent_events}
    ]
    await watcher.close()
    for agent in agents:
        await agent.close()


# PostgreSQL only: a real OS process is slow to start, and Redis deployments run on PostgreSQL.
@pytest.mark.parametrize("database_url", ["postgres"], indirect=True)
@pytest.mark.postgres
async def test_a_vehicle_left_online_by_a_killed_process_goes_offline(
    make_served: Served, redis_prefix: str, database_url: str, tmp_path: Path
) -> None:
    shared = {"redis_url": require_redis(), "redis_prefix": redis_prefix}
    survivor, survivor_url = await make_served(**shared)
    vehicle, token = await survivor.create_vehicle()
    watcher = await Browser.connect(survivor_url, f"token={bearer(survivor)}")
    async with gcs_process(database_url, tmp_path, shared) as doomed_url:
        agent = await FakeAgent.connect(doomed_url, token)
        await agent.send(agent.telemetry())
        await watcher.expect("presence", vehicle_id=vehicle["id"], status="online")
    # SIGKILLed: nobody said goodbye; the survivor's sweep finds the vehicle silent.
    await watcher.expect("presence", vehicle_id=vehicle["id"], status="offline", timeout_s=20.0)
    assert (
        expect(await survivor.viewer.get(f"/api/vehicles/{vehicle['id']}"), 200)["status"]
        == "offline"
    )
    await watcher.close()
    await agent.wait_closed()


@contextlib.asynccontextmanager
async def gcs_process(
    database_url: str, tmp_path: Path, shared: dict[str, str]
) -> AsyncIterator[str]:
    """``skydrop-gcs serve`` as its own OS process; killed with SIGKILL on exit."""
    port = free_port()
    env = {
        **os.environ,
        "SKYDROP_REDIS_URL": shared["redis_url"],
        "SKYDROP_REDIS_PREFIX": shared["redis_prefix"],
        "SKYDROP_WEB_DIR": str(tmp_path / "no-web-ui"),
        **{f"SKYDROP_{key.upper()}": str(value) for key, value in FAST_LINK.items()},
    }
    argv = [sys.executable, "-m", "gcs_server.cli", "--database-url", database_url, "--data-dir",
            str(tmp_path / "killed"), "serve", "--port", str(port)]  # fmt: skip
    with (tmp_path / "killed-gcs.log").open("wb") as log:
        process = await asyncio.create_subprocess_exec(
            *argv, env=env, stdout=log, stderr=subprocess.STDOUT
        )
    try:
        async with asyncio.timeout(30):
            while not tcp_reachable("127.0.0.1", port, timeout_s=0.2):
                assert process.returncode is None, (tmp_path / "killed-gcs.log").read_text()
                await asyncio.sleep(0.1)
        yield f"http://127.0.0.1:{port}"
    finally:
        process.send_signal(signal.SIGKILL)
        await process.wait()
