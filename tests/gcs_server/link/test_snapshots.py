"""Camera snapshots: requested through the REST API, stored (latest per kind), served as JPEG."""

from __future__ import annotations

import base64

import cv2
import numpy as np

from skydrop_contracts.link import GcsAck, LinkError, RequestSnapshot, Snapshot
from tests.support.gcs import Gcs
from tests.support.gcs_client import expect

from .conftest import started_delivery, token_for
from .peers import Browser, FakeAgent
from .test_live import bearer


def jpeg(shade: int) -> bytes:
    image = np.full((72, 90, 3), shade, dtype=np.uint8)
    ok, encoded = cv2.imencode(".jpg", image)
    assert ok
    return encoded.tobytes()


def snapshot_of(data: bytes, **fields: object) -> Snapshot:
    return Snapshot(jpeg_base64=base64.b64encode(data).decode(), width=90, height=72, **fields)


async def send_acked(agent: FakeAgent, snapshot: Snapshot) -> None:
    await agent.send(snapshot)
    await agent.expect(GcsAck, lambda ack: ack.ref_id == snapshot.id)


async def test_request_store_and_fetch(gcs: Gcs, base_url: str) -> None:
    agent, delivery = await started_delivery(gcs, base_url)
    vid, did = delivery["vehicle_id"], delivery["id"]
    watcher = await Browser.connect(base_url, f"token={bearer(gcs)}")
    expect(await gcs.viewer.post(f"/api/vehicles/{vid}/snapshot"), 403)
    requested = expect(await gcs.operator.post(f"/api/vehicles/{vid}/snapshot"), 202)
    assert requested["delivery_id"] == did
    request = await agent.expect(RequestSnapshot)
    assert request.delivery_id == did

    picture = jpeg(40)
    await send_acked(
        agent,
        snapshot_of(picture, delivery_id=did, detection_box_px=(1, 2, 30, 40), detection_score=0.9),
    )
    live = await watcher.expect("snapshot", vehicle_id=vid, reason="requested")
    assert live["detection_box_px"] == [1.0, 2.0, 30.0, 40.0] and live["delivery_id"] == did
    served = await gcs.viewer.get(live["url"])
    assert served.status_code == 200 and served.headers["content-type"] == "image/jpeg"
    assert served.content == picture
    assert (await gcs.viewer.get(f"/api/vehicles/{vid}/snapshot.jpg")).content == picture

    # The drop's confirmation is what the delivery shows, even after newer pictures.
    proof = jpeg(200)
    await send_acked(agent, snapshot_of(proof, delivery_id=did, reason="delivery_confirmation"))
    newer = jpeg(90)
    await send_acked(agent, snapshot_of(newer, delivery_id=did))
    assert (await gcs.viewer.get(f"/api/deliveries/{did}/snapshot.jpg")).content == proof
    assert (await gcs.viewer.get(f"/api/vehicles/{vid}/snapshot.jpg")).content == newer
    # A newer picture of the same kind replaces the older one.
    expect(await gcs.viewer.get(live["url"]), 404)
    await watcher.close()
    await agent.close()


async def test_resent_snapshot_is_stored_once(gcs: Gcs, base_url: str) -> None:
    vid, token = await token_for(gcs)
    agent = await FakeAgent.connect(base_url, token)
    snapshot = snapshot_of(jpeg(10))
    await send_acked(agent, snapshot)
    first = (await gcs.viewer.get(f"/api/vehicles/{vid}/snapshot.jpg")).headers["x-snapshot-id"]
    await send_acked(agent, snapshot)
    assert (await gcs.viewer.get(f"/api/vehicles/{vid}/snapshot.jpg")).headers[
        "x-snapshot-id"
    ] == first
    await agent.close()


async def test_not_a_jpeg_is_refused_and_acked(gcs: Gcs, base_url: str) -> None:
    vid, token = await token_for(gcs)
    agent = await FakeAgent.connect(base_url, token)
    await refused_and_acked(agent, snapshot_of(b"GIF89a not a jpeg"), "not a JPEG")
    await refused_and_acked(agent, Snapshot(jpeg_base64="@@@", width=1, height=1), "base64")
    expect(await gcs.viewer.get(f"/api/vehicles/{vid}/snapshot.jpg"), 404)
    await agent.close()


async def refused_and_acked(agent: FakeAgent, bad: Snapshot, says: str) -> None:
    await agent.send(bad)
    error = await agent.expect(LinkError)
    assert says in error.message and error.ref_id == bad.id
    await agent.expect(GcsAck, lambda ack: ack.ref_id == bad.id)


async def test_request_for_an_offline_vehicle_is_a_conflict(gcs: Gcs, base_url: str) -> None:
    vid, _ = await token_for(gcs)
    refused = expect(await gcs.operator.post(f"/api/vehicles/{vid}/snapshot"), 409)
    assert "offline" in refused["detail"]
    expect(await gcs.operator.post("/api/vehicles/999/snapshot"), 404)
