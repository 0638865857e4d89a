"""Fleet and dispatch: vehicle operational status and battery, destination pads, parcel priority and pad.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-21
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0004"
down_revision: str | None = "0003"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "pads",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("name", sa.String(length=128), nullable=False),
        sa.Column("lat", sa.Double(), nullable=False),
        sa.Column("lon", sa.Double(), nullable=False),
        sa.Column("alt_amsl", sa.Double(), nullable=False),
        sa.Column("has_marker", sa.Boolean(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_pads")),
        sa.UniqueConstraint("name", name=op.f("uq_pads_name")),
    )
    # Existing rows get a value through a server default, dropped again so the
    # schema matches the models (which set their defaults in Python).
    with op.batch_alter_table("vehicles") as batch:
        batch.add_column(
            sa.Column(
                "ops_status", sa.String(length=32), nullable=False, server_default="available"
            )
        )
        batch.add_column(
            sa.Column("ops_reason", sa.String(length=500), nullable=False, server_default="")
        )
        batch.add_column(
            sa.Column(
                "ops_changed_at",
                sa.DateTime(timezone=True),
                nullable=False,
                server_default=sa.func.current_timestamp(),
            )
        )
        batch.add_column(sa.Column("battery_pct", sa.Double(), nullable=True))
    with op.batch_alter_table("vehicles") as batch:
        for column in ("ops_status", "ops_reason", "ops_changed_at"):
            batch.alter_column(column, server_default=None)
    with op.batch_alter_table("parcels") as batch:
        batch.add_column(sa.Column("priority", sa.Integer(), nullable=False, server_default="0"))
        batch.add_column(sa.Column("destination_pad_id", sa.Integer(), nullable=True))
        batch.create_foreign_key(
            op.f("fk_parcels_destination_pad_id_pads"),
            "pads",
            ["destination_pad_id"],
            ["id"],
            ondelete="RESTRICT",
        )
        batch.create_index(op.f("ix_parcels_destination_pad_id"), ["destination_pad_id"])
    with op.batch_alter_table("parcels") as batch:
        batch.alter_column("priority", server_default=None)


def downgrade() -> None:
    with op.batch_alter_table("parcels") as batch:
        batch.drop_index(op.f("ix_parcels_destination_pad_id"))
        batch.drop_constraint(op.f("fk_parcels_destination_pad_id_pads"), type_="foreignkey")
        batch.drop_column("destination_pad_id")
        batch.drop_column("priority")
    with op.batch_alter_table("vehicles") as batch:
        for column in ("battery_pct", "ops_changed_at", "ops_reason", "ops_status"):
            batch.drop_column(column)
    op.drop_table("pads")
