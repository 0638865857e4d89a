"""Vehicle request and response shapes. "The paper" is the reference paper cited in docs/architecture.md."""

from __future__ import annotations

from datetime import datetime
from typing import Literal

from pydantic import Field, model_validator

from skydrop_contracts.enums import AgentState, DeliveryStatus, VehicleStatus
from skydrop_contracts.geo import GeoPoint

from ..models.vehicle import OpsStatus
from .common import ApiModel, Name64, OutModel, Text500


class FlightLimits(ApiModel):
    """A vehicle's flight envelope; omitted fields take the configured defaults (the paper's hexacopter)."""

    flight_time_s: float | None = Field(
        default=None, gt=0, le=36000, description="flight time on one battery, s"
    )
    cruise_speed_m_s: float | None = Field(default=None, gt=0, le=50)
    climb_speed_m_s: float | None = Field(default=None, gt=0, le=20)
    descent_speed_m_s: float | None = Field(default=None, gt=0, le=20)
    max_payload_kg: float | None = Field(default=None, gt=0, le=100)
    battery_reserve_pct: float | None = Field(default=None, ge=0, lt=100)


class VehicleCreate(ApiModel):
    name: Name64
    description: Text500 = ""
    home: GeoPoint = Field(description="the home pad, where routes start (dp_1)")
    limits: FlightLimits = Field(default_factory=FlightLimits)


class VehicleUpdate(ApiModel):
    """Only the fields given change."""

    name: Name64 | None = None
    description: Text500 | None = None
    home: GeoPoint | None = None
    limits: FlightLimits | None = None
    disabled: bool | None = None


class VehicleOut(OutModel):
    id: int
    name: str
    description: str
    home: GeoPoint
    status: VehicleStatus
    last_seen_at: datetime | None
    agent_version: str | None
    disabled: bool
    ops_status: OpsStatus = Field(
        description="available, in_flight, turnaround (after a landing) or maintenance (admin-set)"
    )
    ops_reason: str = Field(description="why it is in maintenance; empty otherwise")
    ops_changed_at: datetime
    battery_pct: float | None = Field(description="the battery the agent last reported, %")
    flight_time_s: float
    cruise_speed_m_s: float
    climb_speed_m_s: float
    descent_speed_m_s: float
    max_payload_kg: float
    battery_reserve_pct: float
    created_at: datetime


class VehicleRegistered(ApiModel):
    vehicle: VehicleOut
    token: str = Field(
        description="the agent's token (SKYDROP_AGENT_TOKEN); shown only now, store it safely"
    )


class OpsStatusUpdate(ApiModel):
    """Put a vehicle into maintenance (a reason is required) or make it available again."""

    status: Literal[OpsStatus.AVAILABLE, OpsStatus.MAINTENANCE]
    reason: Text500 = ""

    @model_validator(mode="after")
    def _reason_for_maintenance(self) -> OpsStatusUpdate:
        if self.status is OpsStatus.MAINTENANCE and not self.reason:
            raise ValueError("maintenance needs a reason")
        if self.status is OpsStatus.AVAILABLE:
            self.reason = ""
        return self


class CurrentDelivery(OutModel):
    id: int
    status: DeliveryStatus
    agent_state: AgentState | None
    started_at: datetime | None
    estimated_flight_time_s: float
    progress: float = Field(
        description="share of the estimated flight time flown, 0..1 (0 before the start)"
    )


class FleetVehicle(ApiModel):
    vehicle: VehicleOut
    delivery: CurrentDelivery | None = Field(
        description="the delivery it is flying, else its next planned one"
    )
