"""allibot_runs: one row per repeat of an episode.

Revision ID: 0001
Revises:
Create Date: 2026-12-12
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "allibot_runs",
        sa.Column("id", sa.Integer(), autoincrement=True, nullable=False),
        sa.Column("kind", sa.String(length=16), server_default="tune", nullable=False),
        sa.Column("study_name", sa.String(length=512), nullable=True),
        sa.Column("trial_number", sa.Integer(), nullable=True),
        sa.Column("point_number", sa.Integer(), nullable=True),
        sa.Column("repeat_index", sa.Integer(), nullable=False),
        sa.Column("backend", sa.String(length=64), nullable=False),
        sa.Column("terrain_name", sa.String(length=256), nullable=False),
        sa.Column("terrain_sha256", sa.String(length=64), nullable=False),
        sa.Column("terrain_text", sa.Text(), nullable=False),
        sa.Column("params", sa.JSON(), nullable=False),
        sa.Column("seed", sa.Integer(), nullable=False),
        sa.Column("started_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("ended_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("outcome", sa.String(length=32), nullable=False),
        sa.Column("travel_time_s", sa.Float(), nullable=False),
        sa.Column("distance_m", sa.Float(), nullable=False),
        sa.Column("progress_m", sa.Float(), nullable=False),
        sa.Column("speed_cm_s", sa.Float(), nullable=True),
        sa.Column("trajectory", sa.JSON(), nullable=False),
        sa.Column("recording", sa.JSON(), nullable=False),
        sa.Column("calibration_id", sa.Integer(), nullable=True),
        sa.Column("allibot_version", sa.String(length=64), nullable=False),
        sa.Column("message", sa.Text(), nullable=False),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_allibot_runs")),
    )
    with op.batch_alter_table("allibot_runs") as batch_op:
        batch_op.create_index(
            op.f("ix_allibot_runs_study_name_trial_number"),
            ["study_name", "trial_number"],
            unique=False,
        )
        batch_op.create_index(
            op.f("ix_allibot_runs_study_name_point_number_repeat_index"),
            ["study_name", "point_number", "repeat_index"],
            unique=False,
        )


def downgrade() -> None:
    with op.batch_alter_table("allibot_runs") as batch_op:
        batch_op.drop_index(op.f("ix_allibot_runs_study_name_point_number_repeat_index"))
        batch_op.drop_index(op.f("ix_allibot_runs_study_name_trial_number"))
    op.drop_table("allibot_runs")
