"""Destination pads: registered landing spots that dispatch routes parcels to."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import String
from sqlalchemy.orm import Mapped, mapped_column

from skydrop_contracts.geo import GeoPoint

from .base import Base, UtcDateTime, utc_now


class Pad(Base):
    __tablename__ = "pads"

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(128), unique=True)
    lat: Mapped[float]
    lon: Mapped[float]
    alt_amsl: Mapped[float]
    #: An H marker is there: the vehicle can land on it by vision, else by position.
    has_marker: Mapped[bool] = mapped_column(default=True)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)

    @property
    def position(self) -> GeoPoint:
        return GeoPoint(lat=self.lat, lon=self.lon, alt_amsl=self.alt_amsl)
