"""Thinned track storage: about one point a second per vehicle, one more at every event."""

from __future__ import annotations

import asyncio
from datetime import datetime

from skydrop_contracts.enums import AgentState as S
from skydrop_contracts.enums import EventKind as K
from skydrop_contracts.link import GcsAck, LinkError
from tests.support.gcs import Gcs
from tests.support.gcs_client import expect

from .conftest import started_delivery, token_for
from .peers import FakeAgent


async def test_track_is_thinned_to_one_hertz_plus_events(gcs: Gcs, base_url: str) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    did = delivery["id"]
    sent = []
    takeoff = agent.event(K.STATE_CHANGED, S.TAKEOFF, did)
    for i in range(50):  # 20 Hz for 2.5 s
        telemetry = agent.telemetry(
            delivery_id=did, state=S.ENROUTE, lat_deg=36.3831 + i * 1e-5, vel_n_m_s=3.0, vel_e_m_s=4.0,
            battery_pct=90.0, flight_mode="MISSION",
        )  # fmt: skip
        await agent.send(telemetry)
        sent.append(telemetry)
        if i == 25:
            await agent.send(takeoff)
            await agent.expect(GcsAck, lambda ack: ack.ref_id == takeoff.id)
        await asyncio.sleep(0.05)
    await asyncio.sleep(1.3)  # the recorder flushes once a second
    track = expect(await gcs.viewer.get(f"/api/deliveries/{did}"), 200)["track"]
    # About one point a second over the span sent (2.5 s unless the machine is slow), plus
    # one at the event (the sample just before it).
    span_s = (sent[-1].ts - sent[0].ts).total_seconds()
    assert int(span_s) <= len(track) <= int(span_s) + 3, (len(track), span_s)
    stamps = [datetime.fromisoformat(p["ts"]) for p in track]
    assert stamps == sorted(stamps)
    by_ts = {t.ts: t for t in sent}
    assert all(stamp in by_ts for stamp in stamps)  # stored points are real samples
    assert sent[25].ts in stamps  # the sample at the event
    first = track[0]
    assert (first["speed_m_s"], first["battery_pct"], first["flight_mode"]) == (
        5.0,
        90.0,
        "MISSION",
    )
    gaps = [(b - a).total_seconds() for a, b in zip(stamps, stamps[1:], strict=False)]
    assert sum(1 for gap in gaps if gap < 0.9) <= 1  # only the event point sits closer
    await agent.close()


async def test_telemetry_naming_another_vehicles_delivery_is_refused(
    gcs: Gcs, base_url: str
) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    _, other_token = await token_for(gcs)
    intruder = await FakeAgent.connect(base_url, other_token)
    await intruder.send(intruder.telemetry(delivery_id=delivery["id"], state=S.ENROUTE))
    error = await intruder.expect(LinkError)
    assert "not this vehicle's" in error.message
    await asyncio.sleep(1.2)
    assert expect(await gcs.viewer.get(f"/api/deliveries/{delivery['id']}"), 200)["track"] == []
    await intruder.close()
    await agent.close()
