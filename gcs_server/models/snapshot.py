"""Camera snapshots from the agents: the latest of each kind per vehicle and delivery."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import JSON, ForeignKey, Index, LargeBinary, String
from sqlalchemy.orm import Mapped, mapped_column

from .base import Base, BigId, UtcDateTime, utc_now


class CameraSnapshot(Base):
    """A JPEG with the detection drawn; ``reason`` delivery_confirmation is the proof of drop."""

    __tablename__ = "camera_snapshots"
    __table_args__ = (
        Index(
            "ix_camera_snapshots_vehicle_id_delivery_id_reason",
            "vehicle_id",
            "delivery_id",
            "reason",
        ),
    )

    id: Mapped[int] = mapped_column(BigId, primary_key=True)
    #: The agent's message id: a resent snapshot is stored once.
    message_id: Mapped[str] = mapped_column(String(64), unique=True)
    vehicle_id: Mapped[int] = mapped_column(ForeignKey("vehicles.id", ondelete="CASCADE"))
    delivery_id: Mapped[int | None] = mapped_column(
        ForeignKey("deliveries.id", ondelete="CASCADE"), index=True
    )
    reason: Mapped[str] = mapped_column(String(32))
    width: Mapped[int]
    height: Mapped[int]
    #: [x_min, y_min, x_max, y_max] in pixels, or None.
    detection_box_px: Mapped[list[float] | None] = mapped_column(JSON)
    detection_score: Mapped[float | None]
    jpeg: Mapped[bytes] = mapped_column(LargeBinary)
    #: Agent time of the picture.
    taken_at: Mapped[datetime] = mapped_column(UtcDateTime)
    received_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
