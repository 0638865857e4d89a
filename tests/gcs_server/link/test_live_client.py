"""The coalesced fan-out: per-tick batches, the newest telemetry per vehicle, every other message.

From the publishing parts through the hub (both kinds, and two Redis hubs for two
processes) to a browser's outbox; the WebSockets are in test_live.py.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import Callable
from typing import Any

import pytest

from gcs_server.hub.base import Hub, HubError
from gcs_server.hub.live import (
    MAX_BACKLOG,
    Coalescer,
    Item,
    LiveBatcher,
    LiveClient,
    LiveFanout,
    SlowClient,
    pack,
    unpack,
)

TICK_S = 0.02


def telemetry(vehicle_id: int, seq: int) -> Item:
    text = json.dumps({"type": "telemetry", "vehicle_id": vehicle_id, "telemetry": {"seq": seq}})
    return Item("telemetry", vehicle_id, text)


def event(vehicle_id: int | None, seq: int) -> Item:
    return Item(
        "event", vehicle_id, json.dumps({"type": "event", "vehicle_id": vehicle_id, "seq": seq})
    )


def frame_of(items: list[Item]) -> str:
    return "[" + ",".join(i.text for i in items) + "]"


def label(message: dict[str, Any]) -> tuple[str, int | None, int]:
    seq = message["telemetry"]["seq"] if message["type"] == "telemetry" else message.get("seq", 0)
    return message["type"], message.get("vehicle_id"), seq


@pytest.mark.parametrize("vehicle_id", [7, None])
def test_pack_round_trip(vehicle_id: int | None) -> None:
    items = [
        Item("x", vehicle_id, '{"note": "a\\nb"}'),
        Item("y", 3, "{}"),
        Item("z", None, "\n\n"),
    ]
    assert unpack(pack(items)) == items
    assert unpack("") == []


@pytest.mark.parametrize(
    "payload",
    ["telemetry", "telemetry 3\n{}", "telemetry x 2\n{}", "telemetry 3 9\n{}", " 3 2\n{}"],
)
def test_not_a_batch(payload: str) -> None:
    with pytest.raises(ValueError):
        unpack(payload)


def test_coalescer_keeps_order_and_only_the_newest_telemetry() -> None:
    held = Coalescer()
    held.extend([telemetry(1, 1), event(1, 1), telemetry(2, 1), telemetry(1, 2), event(None, 2)])
    held.add(telemetry(1, 3))
    items, superseded = held.take()
    # Vehicle 1's telemetry moved to its latest place; every event stayed, in order.
    assert items == [event(1, 1), telemetry(2, 1), event(None, 2), telemetry(1, 3)]
    assert superseded == 2
    assert not held and held.take() == ([], 0)


async def test_an_idle_browser_gets_the_shared_frame_as_built() -> None:
    client = LiveClient(None)
    items = [telemetry(1, 1), event(1, 1)]
    text = frame_of(items)
    client.offer(items, text)
    assert await client.next_frame() is text


async def test_a_lagging_browser_gets_the_newest_telemetry_and_every_event() -> None:
    client = LiveClient(None)
    ticks = [[telemetry(v, tick) for v in (1, 2)] + [event(1, tick)] for tick in range(1, 6)]
    for items in ticks:  # five ticks while the browser reads none
        client.offer(items, frame_of(items))
    frame = json.loads(await client.next_frame())
    assert frame[0] == {"type": "dropped", "count": 8}
    assert [label(m) for m in frame[1:]] == [
        *[("event", 1, tick) for tick in range(1, 5)], ("telemetry", 1, 5), ("telemetry", 2, 5), ("event", 1, 5),
    ]  # fmt: skip
    client.offer([telemetry(1, 6)], frame_of([telemetry(1, 6)]))  # caught up: shared frames again
    assert [label(m) for m in json.loads(await client.next_frame())] == [("telemetry", 1, 6)]


async def test_a_stalled_browser_is_cut_off() -> None:
    client = LiveClient(None)
    client.offer([event(1, 0)], "[]")
    many = [event(1, seq) for seq in range(MAX_BACKLOG + 1)]
    client.offer(many, frame_of(many))
    with pytest.raises(SlowClient):
        await client.next_frame()


class Fanned:
    """A batcher (one GCS process's publishing parts) and a fan-out (the browsers' process)."""

    def __init__(self, publishing: Hub, serving: Hub) -> None:
        self.batcher = LiveBatcher(publishing, TICK_S)
        self.fanout = LiveFanout(serving)

    async def __aenter__(self) -> Fanned:
        await self.fanout.start()
        await self.batcher.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.batcher.aclose()
        await self.fanout.aclose()


async def read(
    client: LiveClient, until: Callable[[list[dict[str, Any]]], bool], pause_s: float
) -> list[list[dict[str, Any]]]:
    """Frames until ``until`` holds of everything read, ``pause_s`` between frames (a slow reader)."""
    frames: list[list[dict[str, Any]]] = []
    async with asyncio.timeout(15):
        while not until([m for f in frames for m in f]):
            frames.append(json.loads(await client.next_frame()))
            await asyncio.sleep(pause_s)
    return frames


async def publish_mixed(batcher: LiveBatcher, vehicles: int, rounds: int) -> None:
    """Telemetry of every vehicle each round, faster than a tick, with an event every 10th round."""
    for seq in range(1, rounds + 1):
        for vid in range(1, vehicles + 1):
            batcher.add(telemetry(vid, seq))
        if seq % 10 == 0:
            batcher.add(event(seq % vehicles + 1, seq))
        await asyncio.sleep(0.001)


def check_stream(frames: list[list[dict[str, Any]]], vehicles: int, rounds: int) -> int:
    """No stale telemetry after a newer one, the latest of each vehicle, every event once in
    order; returns how many telemetry samples arrived."""
    newest: dict[int, int] = {}
    events: list[int] = []
    samples = 0
    for frame in frames:
        in_frame: set[int] = set()
        for kind, vid, seq in map(label, frame):
            if kind == "telemetry":
                assert vid is not None and vid not in in_frame  # once a vehicle per frame
                assert seq > newest.get(vid, 0)  # never older than what the browser has
                in_frame.add(vid)
                newest[vid] = seq
                samples += 1
            elif kind == "event":
                events.append(seq)
    assert newest == {vid: rounds for vid in range(1, vehicles + 1)}
    assert events == list(range(10, rounds + 1, 10))
    return samples


def everything(vehicles: int, rounds: int) -> Callable[[list[dict[str, Any]]], bool]:
    def done(messages: list[dict[str, Any]]) -> bool:
        last = {
            (m["vehicle_id"], m["telemetry"]["seq"]) for m in messages if m["type"] == "telemetry"
        }
        return all((vid, rounds) in last for vid in range(1, vehicles + 1)) and any(
            m["type"] == "event" and m["seq"] == rounds for m in messages
        )

    return done


async def test_slow_and_fast_browsers_get_the_latest_and_every_event(hub: Hub) -> None:
    vehicles, rounds = 20, 200
    async with Fanned(hub, hub) as fanned:
        fast, slow = fanned.fanout.connect(None), fanned.fanout.connect(None)
        publishing = asyncio.create_task(publish_mixed(fanned.batcher, vehicles, rounds))
        fast_frames, slow_frames = await asyncio.gather(
            read(fast, everything(vehicles, rounds), 0.0),
            read(slow, everything(vehicles, rounds), 0.15),
        )
        await publishing
    fast_samples = check_stream(fast_frames, vehicles, rounds)
    slow_samples = check_stream(slow_frames, vehicles, rounds)
    assert slow_samples < fast_samples  # the slow one was told only the latest
    assert any(m["type"] == "dropped" for f in slow_frames for m in f)


async def test_a_browser_filter_gets_its_vehicles_and_fleet_wide_messages(hub: Hub) -> None:
    async with Fanned(hub, hub) as fanned:
        watcher = fanned.fanout.connect([2])
        fanned.batcher.add(telemetry(1, 1))
        fanned.batcher.add(event(None, 1))
        fanned.batcher.add(telemetry(2, 1))
        async with asyncio.timeout(5):
            frame = json.loads(await watcher.next_frame())
    assert [label(m) for m in frame] == [("event", None, 1), ("telemetry", 2, 1)]


@pytest.mark.redis
async def test_redis_carries_the_batches_of_one_process_to_another(
    make_hub: Callable[[str], Hub],
) -> None:
    publishing, serving = make_hub("redis"), make_hub("redis")
    await publishing.start()
    await serving.start()
    vehicles, rounds = 30, 100
    async with Fanned(publishing, serving) as fanned:
        browser = fanned.fanout.connect(None)
        publishing_task = asyncio.create_task(publish_mixed(fanned.batcher, vehicles, rounds))
        frames = await read(browser, everything(vehicles, rounds), 0.0)
        await publishing_task
    check_stream(frames, vehicles, rounds)


async def test_a_hub_that_refuses_costs_that_batch_only(hub: Hub) -> None:
    async with Fanned(hub, hub) as fanned:
        browser = fanned.fanout.connect(None)
        real_publish = hub.publish

        async def refuse(topic: str, payload: str) -> None:
            raise HubError("Redis is unreachable")

        hub.publish = refuse  # type: ignore[method-assign]
        fanned.batcher.add(event(1, 1))
        await fanned.batcher.flush()  # lost, logged, not raised
        hub.publish = real_publish  # type: ignore[method-assign]
        fanned.batcher.add(event(1, 2))
        async with asyncio.timeout(5):
            frame = json.loads(await browser.next_frame())
    assert [label(m) for m in frame] == [("event", 1, 2)]
