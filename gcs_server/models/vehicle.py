"""Vehicles: a drone with its agent token, home pad and flight limits.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

from datetime import datetime
from enum import StrEnum

from sqlalchemy import String
from sqlalchemy.orm import Mapped, mapped_column

from skydrop_contracts.enums import VehicleStatus
from skydrop_contracts.geo import GeoPoint

from .base import Base, UtcDateTime, str_enum, utc_now


class OpsStatus(StrEnum):
    """What the vehicle can be used for, besides its link (``VehicleStatus``)."""

    AVAILABLE = "available"  # on its pad, ready for a delivery
    IN_FLIGHT = "in_flight"  # a delivery was started and has not ended
    TURNAROUND = "turnaround"  # landed: battery swap or charge before the next delivery
    MAINTENANCE = "maintenance"  # set by an admin with a reason; no delivery may start


class Vehicle(Base):
    __tablename__ = "vehicles"

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(64), unique=True)
    description: Mapped[str] = mapped_column(String(500), default="")
    #: SHA-256 of the secret half of the agent token (``<id>.<secret>``); the token is shown once.
    token_hash: Mapped[str] = mapped_column(String(64))
    home_lat: Mapped[float]
    home_lon: Mapped[float]
    home_alt_amsl: Mapped[float]
    status: Mapped[VehicleStatus] = mapped_column(
        str_enum(VehicleStatus), default=VehicleStatus.OFFLINE
    )
    last_seen_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    agent_version: Mapped[str | None] = mapped_column(String(64))
    disabled: Mapped[bool] = mapped_column(default=False)
    ops_status: Mapped[OpsStatus] = mapped_column(str_enum(OpsStatus), default=OpsStatus.AVAILABLE)
    #: Why an admin set maintenance; empty otherwise.
    ops_reason: Mapped[str] = mapped_column(String(500), default="")
    ops_changed_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    #: The battery the agent last reported (written with ``last_seen_at``), %.
    battery_pct: Mapped[float | None]

    # Flight limits used by route validation; defaults are the paper's hexacopter.
    flight_time_s: Mapped[float]
    cruise_speed_m_s: Mapped[float]
    climb_speed_m_s: Mapped[float]
    descent_speed_m_s: Mapped[float]
    max_payload_kg: Mapped[float]
    battery_reserve_pct: Mapped[float]

    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    updated_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now, onupdate=utc_now)

    @property
    def home(self) -> GeoPoint:
        return GeoPoint(lat=self.home_lat, lon=self.home_lon, alt_amsl=self.home_alt_amsl)
