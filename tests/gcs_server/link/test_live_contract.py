"""The browser live contract: frames parse, reject junk, and the schema names every message."""

from __future__ import annotations

from datetime import UTC, datetime

import pytest
from pydantic import ValidationError

from skydrop_contracts.enums import AgentState, VehicleStatus
from skydrop_contracts.link import Telemetry
from skydrop_contracts.live import (
    LIVE_FRAME,
    LinkHealth,
    LivePresence,
    LiveTelemetry,
    json_schema,
)


def test_frame_round_trips_in_order() -> None:
    now = datetime.now(UTC)
    telemetry = LiveTelemetry(
        vehicle_id=3,
        received_at=now,
        telemetry=Telemetry(
            seq=7, state=AgentState.ENROUTE, autopilot_connected=True, lat_deg=47.1
        ),
    )
    presence = LivePresence(
        vehicle_id=3,
        status=VehicleStatus.STALE,
        last_seen_at=now,
        link=LinkHealth(connected=True, loss_pct=12.5, window_s=10),
    )
    raw = "[" + ",".join(m.model_dump_json() for m in (telemetry, presence)) + "]"
    parsed = LIVE_FRAME.validate_json(raw)
    assert [m.type for m in parsed] == ["telemetry", "presence"]
    assert parsed[0] == telemetry and parsed[1] == presence


@pytest.mark.parametrize(
    "raw",
    [
        '{"type": "dropped", "count": 1}',  # a frame is an array, never a bare object
        '[{"type": "dropped", "count": 0}]',  # count must be positive
        '[{"type": "nope"}]',
        '[{"type": "dropped", "count": 2, "extra": 1}]',
    ],
)
def test_frame_rejects_malformed(raw: str) -> None:
    with pytest.raises(ValidationError):
        LIVE_FRAME.validate_json(raw)


def test_schema_names_every_message() -> None:
    defs = json_schema()["$defs"]
    for name in (
        "LiveFrame",
        "LiveSubscribe",
        "LiveTelemetry",
        "LivePresence",
        "LiveEvent",
        "LiveCommand",
        "LiveDelivery",
        "LiveSnapshot",
        "LiveDropped",
        "LiveState",
    ):
        assert name in defs
    refs = {ref["$ref"] for ref in defs["LiveFrame"]["items"]["oneOf"]}
    assert "#/$defs/LiveState" in refs and len(refs) == 8
