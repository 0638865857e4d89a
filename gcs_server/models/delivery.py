"""Deliveries: a parcel flown by a vehicle along ordered delivery points dp_1..dp_n."""

from __future__ import annotations

from datetime import datetime
from typing import TYPE_CHECKING

from sqlalchemy import JSON, ForeignKey, Index, String
from sqlalchemy.orm import Mapped, mapped_column, relationship

from skydrop_contracts.enums import AgentState, DeliveryStatus
from skydrop_contracts.geo import GeoPoint

from .base import Base, JsonDict, UtcDateTime, str_enum, utc_now
from .parcel import Parcel
from .vehicle import Vehicle

if TYPE_CHECKING:
    from .history import CommandRecord, DeliveryEvent, TrackPoint


class DeliveryPoint(Base):
    """dp_i of a route; ``seq`` 0 is the start (home pad), the last one the destination marker."""

    __tablename__ = "delivery_points"

    delivery_id: Mapped[int] = mapped_column(
        ForeignKey("deliveries.id", ondelete="CASCADE"), primary_key=True
    )
    seq: Mapped[int] = mapped_column(primary_key=True)
    lat: Mapped[float]
    lon: Mapped[float]
    alt_amsl: Mapped[float]

    def geo(self) -> GeoPoint:
        return GeoPoint(lat=self.lat, lon=self.lon, alt_amsl=self.alt_amsl)


class Delivery(Base):
    __tablename__ = "deliveries"
    __table_args__ = (
        Index("ix_deliveries_status_created_at", "status", "created_at"),
        Index("ix_deliveries_vehicle_id_created_at", "vehicle_id", "created_at"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    parcel_id: Mapped[int] = mapped_column(
        ForeignKey("parcels.id", ondelete="RESTRICT"), index=True
    )
    vehicle_id: Mapped[int] = mapped_column(ForeignKey("vehicles.id", ondelete="RESTRICT"))
    status: Mapped[DeliveryStatus] = mapped_column(
        str_enum(DeliveryStatus), default=DeliveryStatus.PLANNED
    )
    #: The agent's fine-grained state, as last reported.
    agent_state: Mapped[AgentState | None] = mapped_column(str_enum(AgentState))
    #: skydrop_contracts.link.LandingSettings as sent in assign_delivery.
    landing_settings: Mapped[JsonDict] = mapped_column(JSON)
    route_length_m: Mapped[float]
    estimated_flight_time_s: Mapped[float]
    created_by_id: Mapped[int | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"))
    started_by_id: Mapped[int | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now, index=True)
    updated_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now, onupdate=utc_now)
    started_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    ended_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    result: Mapped[str] = mapped_column(String(1000), default="")
    #: Horizontal distance between the landing spot and the marker estimate, m (vision landing).
    landing_error_m: Mapped[float | None]
    #: Landing figures of the agent's landing_result event.
    landing_result: Mapped[JsonDict | None] = mapped_column(JSON)
    #: The geofence its vehicle carries (``skydrop_contracts.link.FenceZone`` items) as the GCS
    #: sent it: the assignment's, then each change a zone write made; None before the assignment.
    fence: Mapped[list[JsonDict] | None] = mapped_column(JSON)
    #: How many times a zone write changed that fence since the assignment (0: not yet).
    fence_revision: Mapped[int] = mapped_column(default=0)

    points: Mapped[list[DeliveryPoint]] = relationship(
        order_by=DeliveryPoint.seq, cascade="all, delete-orphan", lazy="selectin"
    )
    parcel: Mapped[Parcel] = relationship(lazy="joined", innerjoin=True)
    vehicle: Mapped[Vehicle] = relationship(lazy="joined", innerjoin=True)
    # History is loaded only on request (services.deliveries.get_detail); touching it otherwise raises.
    events: Mapped[list[DeliveryEvent]] = relationship(
        order_by="[DeliveryEvent.ts, DeliveryEvent.id]", lazy="raise", viewonly=True
    )
    commands: Mapped[list[CommandRecord]] = relationship(
        order_by="CommandRecord.issued_at", lazy="raise", viewonly=True
    )
    track: Mapped[list[TrackPoint]] = relationship(
        order_by="TrackPoint.ts", lazy="raise", viewonly=True
    )

    def route(self) -> list[GeoPoint]:
        return [point.geo() for point in self.points]
