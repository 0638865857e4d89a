"""What happened during a delivery: agent events, operator commands, the flown track."""

from __future__ import annotations

import uuid
from datetime import datetime

from sqlalchemy import JSON, ForeignKey, Index, String, Uuid
from sqlalchemy.orm import Mapped, mapped_column

from skydrop_contracts.enums import AgentState, CommandAction, CommandStatus, EventKind
from skydrop_contracts.link import new_id

from .base import Base, BigId, JsonDict, UtcDateTime, str_enum, utc_now


class DeliveryEvent(Base):
    """An agent event, stored once per ``event_id`` (the agent resends until acked)."""

    __tablename__ = "delivery_events"
    __table_args__ = (Index("ix_delivery_events_delivery_id_ts", "delivery_id", "ts"),)

    id: Mapped[int] = mapped_column(BigId, primary_key=True)
    event_id: Mapped[str] = mapped_column(String(64), unique=True)
    vehicle_id: Mapped[int] = mapped_column(
        ForeignKey("vehicles.id", ondelete="CASCADE"), index=True
    )
    delivery_id: Mapped[int | None] = mapped_column(ForeignKey("deliveries.id", ondelete="CASCADE"))
    seq: Mapped[int]
    kind: Mapped[EventKind] = mapped_column(str_enum(EventKind))
    agent_state: Mapped[AgentState] = mapped_column(str_enum(AgentState))
    message: Mapped[str] = mapped_column(String(1000), default="")
    body: Mapped[JsonDict] = mapped_column(JSON, default=dict)
    #: When the agent says it happened.
    ts: Mapped[datetime] = mapped_column(UtcDateTime)
    received_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)

    @classmethod
    def of_gcs(
        cls,
        vehicle_id: int,
        delivery_id: int,
        kind: EventKind,
        state: AgentState,
        message: str,
        body: JsonDict,
        at: datetime,
    ) -> DeliveryEvent:
        """An event the GCS raises itself: ``seq`` 0 and an id of its own; it moves no delivery on."""
        return cls(event_id=new_id(), vehicle_id=vehicle_id, delivery_id=delivery_id, seq=0,
                   kind=kind, agent_state=state, message=message[:1000], body=body, ts=at,
                   received_at=at)  # fmt: skip


class CommandRecord(Base):
    """An operator command: recorded as pending, closed by the agent's result or a timeout."""

    __tablename__ = "commands"

    id: Mapped[int] = mapped_column(primary_key=True)
    command_id: Mapped[uuid.UUID] = mapped_column(Uuid, unique=True, default=uuid.uuid4)
    delivery_id: Mapped[int] = mapped_column(
        ForeignKey("deliveries.id", ondelete="CASCADE"), index=True
    )
    vehicle_id: Mapped[int] = mapped_column(
        ForeignKey("vehicles.id", ondelete="CASCADE"), index=True
    )
    action: Mapped[CommandAction] = mapped_column(str_enum(CommandAction))
    status: Mapped[CommandStatus] = mapped_column(
        str_enum(CommandStatus), default=CommandStatus.PENDING
    )
    issued_by_id: Mapped[int | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"))
    issued_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    answered_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    result_message: Mapped[str] = mapped_column(String(1000), default="")


class TrackPoint(Base):
    """One stored telemetry sample of a delivery (about 1 Hz)."""

    __tablename__ = "track_points"
    __table_args__ = (Index("ix_track_points_delivery_id_ts", "delivery_id", "ts"),)

    id: Mapped[int] = mapped_column(BigId, primary_key=True)
    delivery_id: Mapped[int] = mapped_column(ForeignKey("deliveries.id", ondelete="CASCADE"))
    vehicle_id: Mapped[int] = mapped_column(ForeignKey("vehicles.id", ondelete="CASCADE"))
    ts: Mapped[datetime] = mapped_column(UtcDateTime)
    lat: Mapped[float]
    lon: Mapped[float]
    alt_amsl: Mapped[float]
    alt_rel: Mapped[float | None]
    speed_m_s: Mapped[float | None]
    heading_rad: Mapped[float | None]
    battery_pct: Mapped[float | None]
    battery_v: Mapped[float | None]
    flight_mode: Mapped[str | None] = mapped_column(String(32))
    agent_state: Mapped[AgentState | None] = mapped_column(str_enum(AgentState))
