"""Live messages: what the GCS pushes to browsers over its live WebSocket (``LIVE_PATH``).

Framing. Every text frame the GCS sends is a JSON **array** of one or more
``LiveMessage`` objects, in the order they happened. Each GCS process sends
its news once a tick (``SKYDROP_LIVE_FRAME_HZ``, 30 Hz by default), so a
browser gets about one frame per tick of each process with news, at most one
every 10 ms; an idle stream sends nothing, and news after a quiet spell goes
at once. ``LIVE_FRAME`` parses one frame.

The first frame after connecting holds one ``state`` message: every known
vehicle's presence and its latest telemetry, so a fresh page draws at once.
After it come ``telemetry``, ``presence`` (on every change of status and about
once a second while the link is up, with link health), ``event``, ``command``,
``delivery`` and ``snapshot`` messages. Telemetry is coalesced: a frame holds
at most one ``telemetry`` per vehicle, its newest sample since the previous
frame, at the place of that sample; a sample superseded by a newer one of the
same vehicle is the only thing ever left out, and a browser never gets a sample
older than one it already has. Every other message arrives, once, in order. A
browser that reads too slowly gets its waiting frames merged the same way and
is told how many samples that superseded with ``dropped``; if messages other
than telemetry pile up the GCS closes the socket with code 1013 and the browser
reconnects and gets a fresh ``state``.

Browser → GCS: optionally one ``subscribe`` object (not an array) at any time
to restrict the stream to some vehicles; by default a browser gets everything.

Authentication: the session cookie of the REST API, or ``?token=<access
token>`` for clients without cookies. A socket without either is closed with
code 4401 right after the handshake.

``python -m skydrop_contracts.live`` prints the JSON Schema the UI generates its
TypeScript types from. Units are in the field names, as in ``link.py``.
"""

from __future__ import annotations

import json
from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter

from .enums import (
    AgentState,
    CommandAction,
    CommandStatus,
    DeliveryStatus,
    EventKind,
    ParcelStatus,
    VehicleStatus,
)
from .link import Telemetry

#: WebSocket path of the browser live stream on the GCS.
LIVE_PATH = "/api/live"
#: Close code for a live socket without a valid session cookie or token.
LIVE_CLOSE_UNAUTHORIZED = 4401
#: Close code for a browser that read too slowly (WebSocket "try again later").
LIVE_CLOSE_TOO_SLOW = 1013


class _Live(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class LiveTelemetry(_Live):
    """A vehicle's newest telemetry since the previous frame, exactly as its agent sent it."""

    type: Literal["telemetry"] = "telemetry"
    vehicle_id: int
    received_at: datetime = Field(description="when the GCS received it (UTC)")
    telemetry: Telemetry


class LinkHealth(_Live):
    """Health of one vehicle's agent link, as the GCS sees it over a sliding window."""

    connected: bool = Field(description="the agent's WebSocket is up (on some GCS process)")
    connected_since: datetime | None = None
    autopilot_connected: bool | None = Field(
        None, description="the agent's own link to the autopilot, from its latest telemetry"
    )
    latency_ms: float | None = Field(
        None,
        description="GCS link round trip as the agent measures it (Telemetry.gcs_link_latency_ms)",
    )
    transit_ms: float | None = Field(
        None,
        description="median agent send → GCS receive time over the window; includes any clock offset",
    )
    loss_pct: float | None = Field(
        None, ge=0, le=100, description="telemetry lost over the window, from Telemetry.seq gaps"
    )
    rate_hz: float | None = Field(
        None, ge=0, description="telemetry received per second over the window"
    )
    window_s: float = Field(gt=0, description="length of the window the figures cover")
    outbox_pending: int | None = Field(
        None, ge=0, description="events the agent still holds unacked"
    )


class LivePresence(_Live):
    """Whether a vehicle is online, stale or offline, and how its link is doing."""

    type: Literal["presence"] = "presence"
    vehicle_id: int
    status: VehicleStatus
    last_seen_at: datetime | None = Field(None, description="GCS time of the latest telemetry")
    agent_state: AgentState | None = None
    delivery_id: int | None = None
    link: LinkHealth


class LiveEvent(_Live):
    """An agent event, sent once when the GCS first stores it."""

    type: Literal["event"] = "event"
    vehicle_id: int
    delivery_id: int | None
    event_id: str = Field(description="the agent's message id of the event (unique)")
    seq: int = Field(ge=0, description="agent-wide event counter")
    kind: EventKind
    state: AgentState
    message: str
    body: dict[str, Any]
    ts: datetime = Field(description="agent time of the event (UTC)")
    received_at: datetime = Field(description="GCS time of first receipt (UTC)")


class LiveCommand(_Live):
    """A command's status: on creation (pending), on its result and on timeout."""

    type: Literal["command"] = "command"
    command_id: str
    vehicle_id: int
    delivery_id: int | None
    action: CommandAction
    status: CommandStatus
    message: str = ""
    created_at: datetime
    updated_at: datetime


class LiveDelivery(_Live):
    """A delivery's status (and its parcel's) after it changed."""

    type: Literal["delivery"] = "delivery"
    delivery_id: int
    vehicle_id: int | None
    status: DeliveryStatus
    parcel_id: int | None
    parcel_status: ParcelStatus | None
    agent_state: AgentState | None = Field(
        None, description="the agent state that caused the change"
    )
    updated_at: datetime


class LiveSnapshot(_Live):
    """A camera snapshot arrived; fetch the JPEG from ``url``."""

    type: Literal["snapshot"] = "snapshot"
    snapshot_id: int
    vehicle_id: int
    delivery_id: int | None
    reason: Literal["requested", "delivery_confirmation", "landing"]
    width: int
    height: int
    detection_box_px: tuple[float, float, float, float] | None = None
    detection_score: float | None = None
    taken_at: datetime = Field(description="agent time of the snapshot (UTC)")
    url: str = Field(description="REST path of the JPEG, relative to the GCS origin")


class LiveDropped(_Live):
    """This browser read too slowly: ``count`` telemetry samples in its waiting frames were
    superseded by newer ones of the same vehicles."""

    type: Literal["dropped"] = "dropped"
    count: int = Field(gt=0)


class LiveState(_Live):
    """First message on every live socket: what the GCS knows now."""

    type: Literal["state"] = "state"
    server_time: datetime
    vehicles: list[LivePresence]
    telemetry: list[LiveTelemetry] = Field(description="latest telemetry per vehicle")


LiveMessage = Annotated[
    LiveTelemetry
    | LivePresence
    | LiveEvent
    | LiveCommand
    | LiveDelivery
    | LiveSnapshot
    | LiveDropped
    | LiveState,
    Field(discriminator="type"),
]
LIVE_MESSAGE: TypeAdapter[LiveMessage] = TypeAdapter(LiveMessage)
#: One text frame from the GCS: a JSON array of live messages.
LIVE_FRAME: TypeAdapter[list[LiveMessage]] = TypeAdapter(list[LiveMessage])


class LiveSubscribe(_Live):
    """Browser → GCS: receive only these vehicles (``None``: all vehicles)."""

    type: Literal["subscribe"] = "subscribe"
    vehicle_ids: list[int] | None = Field(None, max_length=1000)


def json_schema() -> dict[str, Any]:
    """JSON Schema of both directions: ``LiveFrame`` (GCS → browser) and ``LiveSubscribe``."""
    frame = LIVE_FRAME.json_schema(ref_template="#/$defs/{model}")
    subscribe = LiveSubscribe.model_json_schema(ref_template="#/$defs/{model}")
    defs: dict[str, Any] = {**frame.pop("$defs", {}), **subscribe.pop("$defs", {})}
    defs["LiveFrame"] = frame
    defs["LiveSubscribe"] = subscribe
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "SkydropLive",
        "$defs": defs,
        "oneOf": [{"$ref": "#/$defs/LiveFrame"}, {"$ref": "#/$defs/LiveSubscribe"}],
    }


if __name__ == "__main__":
    print(json.dumps(json_schema(), indent=2))
