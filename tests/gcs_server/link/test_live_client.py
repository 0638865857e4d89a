"""A browser's outbox: merged frames, newest telemetry when it lags, cut off when it stalls."""

from __future__ import annotations

import json

import pytest

from gcs_server.hub.live import (
    MAX_BACKLOG,
    MAX_QUEUED,
    Item,
    LiveClient,
    SlowClient,
    envelope,
    open_envelope,
)


def telemetry(vehicle_id: int, seq: int) -> Item:
    return Item(
        "telemetry",
        vehicle_id,
        json.dumps({"type": "telemetry", "vehicle_id": vehicle_id, "seq": seq}),
    )


def other(kind: str, vehicle_id: int | None = 1) -> Item:
    return Item(kind, vehicle_id, json.dumps({"type": kind}))


async def test_queued_messages_go_out_as_one_frame_in_order() -> None:
    client = LiveClient(None)
    client.offer([telemetry(1, seq) for seq in range(3)])
    client.offer([telemetry(1, 3), other("event")])
    frame = json.loads(await client.next_frame())
    assert [m.get("seq", m["type"]) for m in frame] == [0, 1, 2, 3, "event"]


async def test_a_lagging_browser_gets_the_newest_telemetry_of_each_vehicle() -> None:
    client = LiveClient(None)
    client.offer([telemetry(seq % 2, seq) for seq in range(MAX_QUEUED)])
    client.offer([other("command")])  # past the limit: older telemetry is superseded
    client.offer([telemetry(0, MAX_QUEUED), telemetry(1, MAX_QUEUED + 1)])
    frame = json.loads(await client.next_frame())
    assert frame[0] == {"type": "dropped", "count": MAX_QUEUED - 2}
    assert [m.get("seq", m["type"]) for m in frame[1:]] == [
        MAX_QUEUED - 2, MAX_QUEUED - 1, "command", MAX_QUEUED, MAX_QUEUED + 1,
    ]  # fmt: skip


async def test_a_stalled_browser_is_cut_off() -> None:
    client = LiveClient(None)
    client.offer([other("event") for _ in range(MAX_BACKLOG + 1)])
    with pytest.raises(SlowClient):
        await client.next_frame()


async def test_vehicle_filter() -> None:
    client = LiveClient([1, 2])
    client.offer([telemetry(3, 0), telemetry(2, 1), other("notice", None)])
    assert [m["type"] for m in json.loads(await client.next_frame())] == ["telemetry", "notice"]
    assert client.wants(2) and not client.wants(3) and client.wants(None)


@pytest.mark.parametrize("vehicle_id", [7, None])
def test_envelope_round_trip(vehicle_id: int | None) -> None:
    text = '{"type": "x", "note": "a\\nb"}'
    assert open_envelope(envelope("x", vehicle_id, text)) == Item("x", vehicle_id, text)


@pytest.mark.parametrize("payload", ["", "telemetry", "telemetry 3", "telemetry x\n{}"])
def test_not_an_envelope(payload: str) -> None:
    with pytest.raises(ValueError):
        open_envelope(payload)
