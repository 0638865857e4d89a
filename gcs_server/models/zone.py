"""Airspace zones: keep-out areas, keep-in operating areas and known obstacles (buildings, masts)."""

from __future__ import annotations

from datetime import datetime
from enum import StrEnum

from sqlalchemy import JSON, ForeignKey, String
from sqlalchemy.orm import Mapped, mapped_column

from .base import Base, JsonDict, UtcDateTime, str_enum, utc_now


class ZoneKind(StrEnum):
    #: Nothing may fly inside it between its floor and ceiling.
    KEEP_OUT = "keep_out"
    #: Where flying is allowed: with any active, every leg stays inside one, between floor and ceiling.
    KEEP_IN = "keep_in"
    #: A known structure, from the ground (floor) to its top (ceiling); a keep-out zone by another name.
    OBSTACLE = "obstacle"


class Zone(Base):
    __tablename__ = "zones"

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(128))
    reason: Mapped[str] = mapped_column(String(500), default="")
    kind: Mapped[ZoneKind] = mapped_column(str_enum(ZoneKind), index=True)
    #: ``{"type": "polygon", "vertices": [{"lat", "lon"}, …]}`` or
    #: ``{"type": "circle", "center": {"lat", "lon"}, "radius_m": r}`` (schemas.zones.ZoneGeometry).
    geometry: Mapped[JsonDict] = mapped_column(JSON)
    floor_amsl_m: Mapped[float]
    ceiling_amsl_m: Mapped[float]
    #: Active from/until (UTC); None: without a start or an end.
    active_from: Mapped[datetime | None] = mapped_column(UtcDateTime)
    active_until: Mapped[datetime | None] = mapped_column(UtcDateTime)
    created_by_id: Mapped[int | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    updated_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now, onupdate=utc_now)

    def active_during(self, start: datetime, end: datetime) -> bool:
        """Whether the zone's active window overlaps [start, end]."""
        return (self.active_from is None or self.active_from <= end) and (
            self.active_until is None or self.active_until >= start
        )
