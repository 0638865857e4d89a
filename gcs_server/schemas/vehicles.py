"""Vehicle request and response shapes. "The paper" is the reference paper cited in docs/architecture.md."""

from __future__ import annotations

from datetime import datetime

from pydantic import Field

from skydrop_contracts.enums import VehicleStatus
from skydrop_contracts.geo import GeoPoint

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
