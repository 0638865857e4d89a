"""The geofence a delivery's vehicle carries, so a zone written in flight reaches it.

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-24
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0005"
down_revision: str | None = "0004"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # Existing rows get 0 through a server default, dropped again so the schema matches the
    # models (which set their defaults in Python).
    with op.batch_alter_table("deliveries") as batch:
        batch.add_column(sa.Column("fence", sa.JSON(), nullable=True))
        batch.add_column(
            sa.Column("fence_revision", sa.Integer(), nullable=False, server_default="0")
        )
    with op.batch_alter_table("deliveries") as batch:
        batch.alter_column("fence_revision", server_default=None)


def downgrade() -> None:
    with op.batch_alter_table("deliveries") as batch:
        batch.drop_column("fence_revision")
        batch.drop_column("fence")
