"""The on-disk outbox: events kept until acked, counters and applied commands survive a restart."""

from __future__ import annotations

from pathlib import Path

from drone_agent.outbox import KEEP_COMMANDS, Outbox
from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.link import CommandResult, Event, Snapshot


async def test_events_stay_until_acked_in_order(tmp_path: Path) -> None:
    box = await Outbox.open(tmp_path / "a.sqlite3")
    events = [
        await box.add_event(EventKind.WARNING, AgentState.IDLE, 1, f"m{i}", {"i": i})
        for i in range(3)
    ]
    assert [e.seq for e in events] == [1, 2, 3]
    assert [i for i, _ in await box.pending()] == [e.id for e in events]
    assert await box.ack(events[1].id)
    assert not await box.ack(events[1].id)  # a second ack changes nothing
    assert not await box.ack("unknown")
    pending = await box.pending()
    assert [Event.model_validate_json(p).message for _, p in pending] == ["m0", "m2"]
    assert await box.pending_count() == 2
    await box.close()


async def test_pending_events_and_the_sequence_survive_a_restart(tmp_path: Path) -> None:
    path = tmp_path / "a.sqlite3"
    box = await Outbox.open(path)
    first = await box.add_event(EventKind.GCS_LINK, AgentState.ENROUTE, 4, "lost", {})
    await box.ack((await box.add_event(EventKind.GCS_LINK, AgentState.ENROUTE, 4, "x", {})).id)
    await box.close()
    box = await Outbox.open(path)
    assert [i for i, _ in await box.pending()] == [first.id]
    nxt = await box.add_event(EventKind.GCS_LINK, AgentState.ENROUTE, 4, "again", {})
    assert nxt.seq == 3  # never reused, even after an ack and a restart
    await box.close()


async def test_snapshots_queue_with_events(tmp_path: Path) -> None:
    box = await Outbox.open(tmp_path / "a.sqlite3")
    snap = Snapshot(jpeg_base64="AAAA", width=4, height=3, reason="delivery_confirmation")
    await box.add_snapshot(snap)
    [(message_id, payload)] = await box.pending()
    assert message_id == snap.id and Snapshot.model_validate_json(payload) == snap
    await box.close()


async def test_commands_are_remembered_across_restarts_and_bounded(tmp_path: Path) -> None:
    path = tmp_path / "a.sqlite3"
    box = await Outbox.open(path)
    result = CommandResult(command_id="c1", ok=True, message="holding", state=AgentState.HOLD)
    await box.record_command(result)
    await box.close()
    box = await Outbox.open(path)
    assert await box.command_result("c1") == result
    assert await box.command_result("nope") is None
    for i in range(KEEP_COMMANDS + 5):
        await box.record_command(CommandResult(command_id=f"k{i}", ok=True, state=AgentState.IDLE))
    ids = await box.applied_command_ids()
    assert len(ids) == KEEP_COMMANDS and ids[0] == f"k{KEEP_COMMANDS + 4}"
    await box.close()


async def test_mission_state_round_trips(tmp_path: Path) -> None:
    box = await Outbox.open(tmp_path / "a.sqlite3")
    assert await box.load_mission_state() is None
    await box.save_mission_state({"state": "enroute", "notes": {"reached": 1}})
    assert await box.load_mission_state() == {"state": "enroute", "notes": {"reached": 1}}
    await box.close()
