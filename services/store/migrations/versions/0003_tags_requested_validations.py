"""Run tags, and the validations clients request (kept across restarts).

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-18
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0003"
down_revision: str | None = "0002"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # a plain ADD/DROP COLUMN, never batch mode: on SQLite batch mode copies the table and
    # drops the old one, and with foreign keys on that drop would cascade to every
    # generation and individual of every run
    op.add_column("runs", sa.Column("tags", sa.JSON(), nullable=False,
                                    server_default=sa.text("'[]'")))
    op.create_table(
        "requested_validations",
        sa.Column("validation_id", sa.String(64), nullable=False),
        sa.Column("run_id", sa.String(64), nullable=False),
        sa.Column("request", sa.JSON(), nullable=False),
        sa.Column("source", sa.Text(), nullable=False),
        sa.Column("status", sa.String(16), nullable=False),
        sa.Column("created_at", sa.Double(), nullable=False),
        sa.Column("finished_at", sa.Double(), nullable=True),
        sa.Column("result", sa.JSON(), nullable=True),
        sa.Column("error", sa.Text(), nullable=True),
        sa.ForeignKeyConstraint(["run_id"], ["runs.run_id"], ondelete="CASCADE",
                                name="fk_requested_validations_run_id_runs"),
        sa.PrimaryKeyConstraint("validation_id", name="pk_requested_validations"),
    )
    op.create_index("ix_requested_validations_run_created", "requested_validations",
                    ["run_id", "created_at"])


def downgrade() -> None:
    op.drop_table("requested_validations")
    op.drop_column("runs", "tags")
