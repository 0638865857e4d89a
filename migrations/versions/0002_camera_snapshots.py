"""Camera snapshots from the agents (latest per vehicle, delivery and reason; delivery confirmations).

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-12
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0002"
down_revision: str | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "camera_snapshots",
        sa.Column("id", sa.BigInteger().with_variant(sa.Integer(), "sqlite"), nullable=False),
        sa.Column("message_id", sa.String(length=64), nullable=False),
        sa.Column("vehicle_id", sa.Integer(), nullable=False),
        sa.Column("delivery_id", sa.Integer(), nullable=True),
        sa.Column("reason", sa.String(length=32), nullable=False),
        sa.Column("width", sa.Integer(), nullable=False),
        sa.Column("height", sa.Integer(), nullable=False),
        sa.Column("detection_box_px", sa.JSON(), nullable=True),
        sa.Column("detection_score", sa.Double(), nullable=True),
        sa.Column("jpeg", sa.LargeBinary(), nullable=False),
        sa.Column("taken_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("received_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["delivery_id"],
            ["deliveries.id"],
            name=op.f("fk_camera_snapshots_delivery_id_deliveries"),
            ondelete="CASCADE",
        ),
        sa.ForeignKeyConstraint(
            ["vehicle_id"],
            ["vehicles.id"],
            name=op.f("fk_camera_snapshots_vehicle_id_vehicles"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_camera_snapshots")),
        sa.UniqueConstraint("message_id", name=op.f("uq_camera_snapshots_message_id")),
    )
    op.create_index(
        "ix_camera_snapshots_vehicle_id_delivery_id_reason",
        "camera_snapshots",
        ["vehicle_id", "delivery_id", "reason"],
    )
    op.create_index(op.f("ix_camera_snapshots_delivery_id"), "camera_snapshots", ["delivery_id"])


def downgrade() -> None:
    op.drop_index(op.f("ix_camera_snapshots_delivery_id"), table_name="camera_snapshots")
    op.drop_index(
        "ix_camera_snapshots_vehicle_id_delivery_id_reason", table_name="camera_snapshots"
    )
    op.drop_table("camera_snapshots")
