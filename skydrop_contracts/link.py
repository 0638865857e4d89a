"""The agent link: JSON messages over one WebSocket that the agent opens to the GCS.

Both sides import this module and nothing else to speak the protocol. Every
message carries ``type``, a unique ``id`` and a UTC timestamp ``ts``. The agent
authenticates the WebSocket handshake with its vehicle token
(``Authorization: Bearer <token>``) and states ``PROTOCOL_VERSION`` in its
``hello``; the GCS answers ``welcome`` or ``error`` and closes.

Delivery guarantees (docs/architecture.md): the agent keeps every ``event`` until
the GCS ``ack``s its id; the GCS stores each event id once; a ``command``
carries ``command_id`` and is applied at most once; its ``command_result``
closes it.

Units are in the field names: ``_deg`` (only latitude/longitude), ``_rad``,
``_m`` (metres), ``_m_s`` (metres per second), ``_v``, ``_pct``, ``_ms``.
Local vectors are NED.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import uuid
from datetime import UTC, datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, model_validator

from .enums import AgentState, CommandAction, EventKind, GpsFix
from .geo import GeoPoint

PROTOCOL_VERSION = 1
#: Largest text frame either side accepts, bytes. Snapshots are the largest messages.
MAX_MESSAGE_BYTES = 512 * 1024
#: WebSocket path on the GCS.
AGENT_LINK_PATH = "/api/agent/link"
#: Seconds the GCS waits for ``hello`` after the handshake before it closes the socket.
HELLO_TIMEOUT_S = 10.0

# WebSocket close codes the GCS uses, each after an ``error`` message saying why.
# 4401/4403/4400 mean retrying with the same token or version cannot help;
# 4409 means a newer connection of the same vehicle took over (do not fight it back).
CLOSE_UNAUTHORIZED = 4401  # missing or wrong vehicle token
CLOSE_FORBIDDEN = 4403  # the vehicle is disabled on the GCS
CLOSE_PROTOCOL = 4400  # protocol version mismatch, or the first message was not a valid hello
CLOSE_HELLO_TIMEOUT = 4408  # no hello within HELLO_TIMEOUT_S
CLOSE_REPLACED = 4409  # another connection of this vehicle replaced this one


def new_id() -> str:
    return uuid.uuid4().hex


def utc_now() -> datetime:
    return datetime.now(UTC)


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    id: str = Field(default_factory=new_id, min_length=1, max_length=64)
    ts: datetime = Field(default_factory=utc_now)


# --------------------------------------------------------------------------- agent → GCS


class Hello(_Message):
    type: Literal["hello"] = "hello"
    protocol_version: int
    agent_version: str = Field(max_length=64)
    state: AgentState
    delivery_id: int | None = None
    #: Ids of commands the agent has already applied, so a resent command is not applied twice.
    applied_command_ids: list[str] = Field(default_factory=list, max_length=1000)


class Telemetry(_Message):
    type: Literal["telemetry"] = "telemetry"
    seq: int = Field(ge=0, description="per-connection counter; gaps are link loss")
    delivery_id: int | None = None
    state: AgentState
    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_amsl_m: float | None = None
    alt_rel_m: float | None = Field(None, description="altitude above the home position")
    vel_n_m_s: float | None = None
    vel_e_m_s: float | None = None
    vel_d_m_s: float | None = None
    roll_rad: float | None = None
    pitch_rad: float | None = None
    yaw_rad: float | None = None
    heading_rad: float | None = Field(
        None, description="course over ground / vehicle heading, 0 = north"
    )
    battery_v: float | None = None
    battery_pct: float | None = Field(None, ge=0, le=100)
    gps_fix: GpsFix | None = None
    gps_satellites: int | None = None
    flight_mode: str | None = Field(
        None, max_length=32, description="PX4 flight mode name, e.g. MISSION"
    )
    armed: bool | None = None
    in_air: bool | None = None
    range_m: float | None = Field(
        None, description="downward range finder, metres; None when out of range"
    )
    autopilot_connected: bool
    gcs_link_latency_ms: float | None = None
    outbox_pending: int = Field(0, ge=0)
    marker_estimate: GeoPoint | None = Field(
        None, description="current landing estimate of the marker"
    )


class Event(_Message):
    type: Literal["event"] = "event"
    seq: int = Field(ge=0, description="agent-wide counter, survives restarts")
    delivery_id: int | None = None
    kind: EventKind
    state: AgentState
    message: str = Field("", max_length=1000)
    body: dict[str, Any] = Field(default_factory=dict)


class CommandResult(_Message):
    type: Literal["command_result"] = "command_result"
    command_id: str = Field(min_length=1, max_length=64)
    ok: bool
    message: str = Field("", max_length=1000)
    state: AgentState


class Snapshot(_Message):
    type: Literal["snapshot"] = "snapshot"
    delivery_id: int | None = None
    jpeg_base64: str = Field(max_length=MAX_MESSAGE_BYTES - 4096)
    width: int = Field(gt=0)
    height: int = Field(gt=0)
    #: Detection drawn on the image, pixels: [x_min, y_min, x_max, y_max], confidence.
    detection_box_px: tuple[float, float, float, float] | None = None
    detection_score: float | None = None
    reason: Literal["requested", "delivery_confirmation", "landing"] = "requested"


class AgentAck(_Message):
    type: Literal["ack"] = "ack"
    ref_id: str = Field(min_length=1, max_length=64)


# --------------------------------------------------------------------------- GCS → agent


class ParcelInfo(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    parcel_id: int
    tracking_code: str = Field(max_length=64)
    weight_kg: float = Field(gt=0)


class LandingSettings(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    use_vision: bool = True
    marker_size_m: float = Field(1.5, gt=0)
    #: What to do when no marker is found over dp_n in time: the paper lands on dp_n.
    on_marker_not_found: Literal["position_land", "search"] = "position_land"
    #: Largest horizontal distance from the marker estimate at which the parcel is dropped.
    drop_tolerance_m: float = Field(0.5, gt=0)


class FencePoint(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    lat: float = Field(ge=-90.0, le=90.0)
    lon: float = Field(ge=-180.0, le=180.0)


class FenceZone(BaseModel):
    """One area of the vehicle's geofence (a polygon or a circle of the MAVLink fence protocol).

    ``inclusion``: the vehicle must stay inside (a keep-in area); otherwise it must stay
    out (a keep-out zone). PX4's fence areas are columns without floor or ceiling.
    """

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    name: str = Field(max_length=128)
    inclusion: bool
    #: Polygon corners in order (the first not repeated at the end); None for a circle.
    vertices: list[FencePoint] | None = Field(None, min_length=3, max_length=500)
    center: FencePoint | None = None
    radius_m: float | None = Field(None, gt=0)

    @model_validator(mode="after")
    def _one_shape(self) -> FenceZone:
        half_circle = (self.center is None) != (self.radius_m is None)
        circle = self.center is not None and self.radius_m is not None
        if half_circle or (self.vertices is not None) == circle:
            raise ValueError("a fence zone has either vertices, or a center and a radius_m")
        return self


class Welcome(_Message):
    type: Literal["welcome"] = "welcome"
    protocol_version: int
    vehicle_id: int
    vehicle_name: str


class AssignDelivery(_Message):
    type: Literal["assign_delivery"] = "assign_delivery"
    delivery_id: int
    points: list[GeoPoint] = Field(min_length=2, max_length=200)
    parcel: ParcelInfo
    landing: LandingSettings = Field(default_factory=LandingSettings)
    #: The zones active during the delivery, to upload as the vehicle's geofence; None: the GCS
    #: sends none (an older GCS), the agent clears the fence on board; [] is no zone.
    fence: list[FenceZone] | None = Field(None, max_length=64)


class UpdateFence(_Message):
    """The zones the vehicle of a delivery under way carries now, after the airspace changed.

    The agent uploads them as the geofence in flight and keeps them as the delivery's fence;
    one for another delivery, or the fence it already holds, changes nothing."""

    type: Literal["update_fence"] = "update_fence"
    delivery_id: int
    fence: list[FenceZone] = Field(max_length=64)
    #: How many times the GCS changed this delivery's fence since its assignment (1, 2, …).
    revision: int = Field(ge=1)


class Command(_Message):
    type: Literal["command"] = "command"
    command_id: str = Field(min_length=1, max_length=64)
    delivery_id: int | None = None
    action: CommandAction


class RequestSnapshot(_Message):
    type: Literal["request_snapshot"] = "request_snapshot"
    delivery_id: int | None = None


class GcsAck(_Message):
    type: Literal["ack"] = "ack"
    ref_id: str = Field(min_length=1, max_length=64)


class LinkError(_Message):
    type: Literal["error"] = "error"
    code: Literal["bad_message", "unauthorized", "protocol_version", "too_large", "internal"]
    message: str = Field(max_length=1000)
    ref_id: str | None = None


AgentMessage = Annotated[
    Hello | Telemetry | Event | CommandResult | Snapshot | AgentAck,
    Field(discriminator="type"),
]
GcsMessage = Annotated[
    Welcome | AssignDelivery | UpdateFence | Command | RequestSnapshot | GcsAck | LinkError,
    Field(discriminator="type"),
]

AGENT_MESSAGE: TypeAdapter[AgentMessage] = TypeAdapter(AgentMessage)
GCS_MESSAGE: TypeAdapter[GcsMessage] = TypeAdapter(GcsMessage)


def parse_agent_message(raw: str | bytes) -> AgentMessage:
    """Parse one frame from an agent; raises ``pydantic.ValidationError`` or ``ValueError``."""
    if len(raw) > MAX_MESSAGE_BYTES:
        raise ValueError(f"message of {len(raw)} bytes exceeds {MAX_MESSAGE_BYTES}")
    return AGENT_MESSAGE.validate_json(raw)


def parse_gcs_message(raw: str | bytes) -> GcsMessage:
    """Parse one frame from the GCS; raises ``pydantic.ValidationError`` or ``ValueError``."""
    if len(raw) > MAX_MESSAGE_BYTES:
        raise ValueError(f"message of {len(raw)} bytes exceeds {MAX_MESSAGE_BYTES}")
    return GCS_MESSAGE.validate_json(raw)


def encode(message: BaseModel) -> str:
    return message.model_dump_json()
