"""allibot_calibrations: floor calibrations of the overhead camera.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-12
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "allibot_calibrations",
        sa.Column("id", sa.Integer(), autoincrement=True, nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("method", sa.String(length=32), nullable=False),
        sa.Column("image_width_px", sa.Integer(), nullable=False),
        sa.Column("image_height_px", sa.Integer(), nullable=False),
        sa.Column("marker_height_m", sa.Float(), nullable=False),
        sa.Column("parallax_corrected", sa.Boolean(), nullable=False),
        sa.Column("rms_px", sa.Float(), nullable=False),
        sa.Column("floor_error_mean_mm", sa.Float(), nullable=False),
        sa.Column("floor_error_max_mm", sa.Float(), nullable=False),
        sa.Column("views", sa.Integer(), nullable=False),
        sa.Column("points", sa.Integer(), nullable=False),
        sa.Column("source", sa.Text(), nullable=False),
        sa.Column("data", sa.JSON(), nullable=False),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_allibot_calibrations")),
    )


def downgrade() -> None:
    op.drop_table("allibot_calibrations")
