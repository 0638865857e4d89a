"""Parcels: what is delivered, to whom."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import ForeignKey, Index, String
from sqlalchemy.orm import Mapped, mapped_column

from skydrop_contracts.enums import ParcelStatus

from .base import Base, UtcDateTime, str_enum, utc_now


class Parcel(Base):
    __tablename__ = "parcels"
    __table_args__ = (Index("ix_parcels_status_created_at", "status", "created_at"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    tracking_code: Mapped[str] = mapped_column(String(32), unique=True)
    description: Mapped[str] = mapped_column(String(500), default="")
    weight_kg: Mapped[float]
    length_m: Mapped[float | None]
    width_m: Mapped[float | None]
    height_m: Mapped[float | None]
    sender_name: Mapped[str] = mapped_column(String(128), default="")
    sender_phone: Mapped[str] = mapped_column(String(32), default="")
    recipient_name: Mapped[str] = mapped_column(String(128))
    recipient_phone: Mapped[str] = mapped_column(String(32))
    recipient_address: Mapped[str] = mapped_column(String(500))
    #: Dispatch takes higher priorities first, then older parcels.
    priority: Mapped[int] = mapped_column(default=0)
    #: Where dispatch flies it; a parcel without one is planned by hand.
    destination_pad_id: Mapped[int | None] = mapped_column(
        ForeignKey("pads.id", ondelete="RESTRICT"), index=True
    )
    status: Mapped[ParcelStatus] = mapped_column(
        str_enum(ParcelStatus), default=ParcelStatus.REGISTERED
    )
    created_by_id: Mapped[int | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now, index=True)
    updated_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now, onupdate=utc_now)
    status_changed_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
