"""Vehicle presence: online → stale → offline when telemetry stops, stored and live, with link health."""

from __future__ import annotations

import asyncio
import contextlib
from typing import Any

from tests.support.gcs import Gcs
from tests.support.gcs_client import expect

from .conftest import token_for
from .peers import FakeAgent
from .test_live import browser


async def stream_with_loss(agent: FakeAgent) -> None:
    """Telemetry at 20 Hz of which every fourth is lost on the way (a seq gap)."""
    seq = 0
    while True:
        seq += 1
        if seq % 4:
            await agent.send(agent.telemetry(seq=seq, gcs_link_latency_ms=12.5, outbox_pending=2))
        await asyncio.sleep(0.05)


def lossy_beat(vehicle_id: int) -> Any:
    def match(item: dict[str, Any]) -> bool:
        loss = item.get("link", {}).get("loss_pct")
        return bool(
            item["type"] == "presence" and item["vehicle_id"] == vehicle_id
            and item["status"] == "online" and loss is not None and 15.0 <= loss <= 35.0
        )  # fmt: skip

    return match


async def test_presence_goes_stale_then_offline_when_telemetry_stops(
    gcs: Gcs, base_url: str
) -> None:
    vehicle_id, token = await token_for(gcs)
    watcher = await browser(gcs, base_url)
    agent = await FakeAgent.connect(base_url, token)
    streaming = asyncio.create_task(stream_with_loss(agent))
    try:
        beat = await watcher.inbox.take(lossy_beat(vehicle_id))
    finally:
        streaming.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await streaming
    link = beat["link"]
    assert (link["connected"], link["latency_ms"], link["outbox_pending"]) == (True, 12.5, 2)
    assert link["autopilot_connected"] is True and link["transit_ms"] is not None
    assert link["rate_hz"] is not None and 5.0 <= link["rate_hz"] <= 20.0
    # Silence: stale after 0.4 s, offline after 1.2 s (the test settings), stored as it is announced.
    await watcher.expect("presence", vehicle_id=vehicle_id, status="stale")
    await watcher.expect("presence", vehicle_id=vehicle_id, status="offline")
    vehicle = expect(await gcs.viewer.get(f"/api/vehicles/{vehicle_id}"), 200)
    assert vehicle["status"] == "offline" and vehicle["last_seen_at"] is not None
    # Telemetry again: back online; the link closed: offline at once.
    await agent.send(agent.telemetry())
    await watcher.expect("presence", vehicle_id=vehicle_id, status="online")
    await agent.close()
    gone = await watcher.expect("presence", vehicle_id=vehicle_id, status="offline")
    assert gone["link"]["connected"] is False
    assert expect(await gcs.viewer.get(f"/api/vehicles/{vehicle_id}"), 200)["status"] == "offline"
    await watcher.close()
