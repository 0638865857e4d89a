from __future__ import annotations

import uuid
from datetime import datetime
from enum import StrEnum
from typing import Any

from pydantic import AliasPath, Field, field_validator

from skydrop_contracts.enums import (
    AgentState,
    CommandAction,
    CommandStatus,
    DeliveryStatus,
    EventKind,
)
from skydrop_contracts.geo import GeoPoint
from skydrop_contracts.link import LandingSettings

from .common import ApiModel, Id, OutModel
from .parcels import ParcelOut
from .vehicles import VehicleOut

Points = list[GeoPoint]


class DeliveryCreate(ApiModel):
    parcel_id: Id
    vehicle_id: Id
    points: Points = Field(
        description="delivery points dp_1..dp_n: dp_1 the start (home pad), dp_n the destination marker; "
        "altitudes AMSL",
        max_length=1000,
    )
    landing: LandingSettings = Field(default_factory=LandingSettings)


class OperatorAction(StrEnum):
    """Commands an operator sends to a delivery under way (``start`` has its own endpoint)."""

    HOLD = CommandAction.HOLD.value
    RESUME = CommandAction.RESUME.value
    LAND = CommandAction.LAND.value
    RETURN_HOME = CommandAction.RETURN_HOME.value
    ABORT = CommandAction.ABORT.value


class CommandCreate(ApiModel):
    action: OperatorAction


class CommandOut(OutModel):
    id: int
    command_id: uuid.UUID
    delivery_id: int
    vehicle_id: int
    action: CommandAction
    status: CommandStatus
    issued_by_id: int | None
    issued_at: datetime
    answered_at: datetime | None
    result_message: str


class EventOut(OutModel):
    id: int
    event_id: str
    seq: int
    kind: EventKind
    agent_state: AgentState
    message: str
    body: dict[str, Any]
    ts: datetime
    received_at: datetime


class TrackPointOut(OutModel):
    ts: datetime
    lat: float
    lon: float
    alt_amsl: float
    alt_rel: float | None
    speed_m_s: float | None
    heading_rad: float | None
    battery_pct: float | None
    battery_v: float | None
    flight_mode: str | None
    agent_state: AgentState | None


class DeliverySummary(OutModel):
    id: int
    parcel_id: int
    vehicle_id: int
    tracking_code: str = Field(
        validation_alias=AliasPath("parcel", "tracking_code"), description="the parcel's"
    )
    vehicle_name: str = Field(validation_alias=AliasPath("vehicle", "name"))
    status: DeliveryStatus
    agent_state: AgentState | None
    route_length_m: float = Field(description="one way, horizontal")
    estimated_flight_time_s: float = Field(description="out and back, with both landings")
    created_by_id: int | None
    started_by_id: int | None
    created_at: datetime
    started_at: datetime | None
    ended_at: datetime | None
    result: str
    landing_error_m: float | None


class DeliveryOut(DeliverySummary):
    points: Points
    landing: LandingSettings = Field(validation_alias="landing_settings")
    landing_result: dict[str, Any] | None

    @field_validator("points", mode="before")
    @classmethod
    def _points_from_rows(cls, value: list[Any]) -> list[GeoPoint]:
        return [GeoPoint.model_validate(point, from_attributes=True) for point in value]


class DeliveryDetail(DeliveryOut):
    parcel: ParcelOut
    vehicle: VehicleOut
    events: list[EventOut]
    commands: list[CommandOut]
    track: list[TrackPointOut]


class StartOut(ApiModel):
    delivery: DeliveryOut
    command: CommandOut
