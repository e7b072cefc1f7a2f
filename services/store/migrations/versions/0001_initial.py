"""Initial schema: runs, generations, individuals, jobs, workers, trajectories, validations.

Revision ID: 0001
Revises:
Create Date: 2025-01-01
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0001"
down_revision: str | None = None
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def _run_fk(table: str) -> sa.ForeignKeyConstraint:
    return sa.ForeignKeyConstraint(["run_id"], ["runs.run_id"], ondelete="CASCADE",
                                   name=f"fk_{table}_run_id_runs")


def upgrade() -> None:
    op.create_table(
        "runs",
        sa.Column("run_id", sa.String(64), nullable=False),
        sa.Column("name", sa.String(200), nullable=False),
        sa.Column("experiment", sa.JSON(), nullable=False),
        sa.Column("seed", sa.Integer(), nullable=False),
        sa.Column("status", sa.String(16), nullable=False),
        sa.Column("created_at", sa.Double(), nullable=False),
        sa.Column("updated_at", sa.Double(), nullable=False),
        sa.Column("generations_done", sa.Integer(), nullable=False),
        sa.Column("engine_state", sa.LargeBinary(), nullable=True),
        sa.Column("best_fitness", sa.Double(), nullable=True),
        sa.Column("message", sa.Text(), nullable=False),
        sa.PrimaryKeyConstraint("run_id", name="pk_runs"),
    )
    op.create_index("ix_runs_status", "runs", ["status"])
    op.create_index("ix_runs_created_at", "runs", ["created_at"])

    op.create_table(
        "generations",
        sa.Column("run_id", sa.String(64), nullable=False),
        sa.Column("generation", sa.Integer(), nullable=False),
        sa.Column("best_fitness", sa.Double(), nullable=True),
        sa.Column("mean_fitness", sa.Double(), nullable=True),
        sa.Column("median_fitness", sa.Double(), nullable=True),
        sa.Column("mean_size", sa.Double(), nullable=True),
        sa.Column("best_size", sa.Integer(), nullable=False),
        sa.Column("evaluations", sa.Integer(), nullable=False),
        sa.Column("seconds", sa.Double(), nullable=False),
        sa.Column("committed_at", sa.Double(), nullable=False),
        sa.Column("extra", sa.JSON(), nullable=False),
        _run_fk("generations"),
        sa.PrimaryKeyConstraint("run_id", "generation", name="pk_generations"),
    )

    op.create_table(
        "individuals",
        sa.Column("run_id", sa.String(64), nullable=False),
        sa.Column("generation", sa.Integer(), nullable=False),
        sa.Column("index", sa.Integer(), nullable=False),
        sa.Column("payload", sa.JSON(), nullable=False),
        sa.Column("fitness", sa.Double(), nullable=True),
        sa.Column("metrics", sa.JSON(), nullable=False),
        sa.ForeignKeyConstraint(["run_id", "generation"],
                                ["generations.run_id", "generations.generation"],
                                ondelete="CASCADE", name="fk_individuals_run_id_generations"),
        sa.PrimaryKeyConstraint("run_id", "generation", "index", name="pk_individuals"),
    )

    op.create_table(
        "jobs",
        sa.Column("job_id", sa.String(128), nullable=False),
        sa.Column("run_id", sa.String(64), nullable=False),
        sa.Column("generation", sa.Integer(), nullable=False),
        sa.Column("attempt", sa.Integer(), nullable=False),
        sa.Column("state", sa.String(16), nullable=False),
        sa.Column("worker_id", sa.String(128), nullable=True),
        sa.Column("lease_deadline", sa.Double(), nullable=True),
        sa.Column("indices", sa.JSON(), nullable=False),
        sa.Column("updated_at", sa.Double(), nullable=False),
        _run_fk("jobs"),
        sa.PrimaryKeyConstraint("job_id", name="pk_jobs"),
    )
    op.create_index("ix_jobs_run_generation", "jobs", ["run_id", "generation"])

    op.create_table(
        "workers",
        sa.Column("worker_id", sa.String(128), nullable=False),
        sa.Column("host", sa.String(255), nullable=False),
        sa.Column("processes", sa.Integer(), nullable=False),
        sa.Column("joined_at", sa.Double(), nullable=False),
        sa.Column("left_at", sa.Double(), nullable=True),
        sa.Column("evaluations", sa.Integer(), nullable=False),
        sa.Column("throughput", sa.Double(), nullable=False),
        sa.PrimaryKeyConstraint("worker_id", name="pk_workers"),
    )
    op.create_index("ix_workers_joined_at", "workers", ["joined_at"])

    op.create_table(
        "trajectories",
        sa.Column("run_id", sa.String(64), nullable=False),
        sa.Column("generation", sa.Integer(), nullable=False),
        sa.Column("kind", sa.String(16), nullable=False),
        sa.Column("index", sa.Integer(), nullable=False),
        sa.Column("data", sa.LargeBinary(), nullable=False),
        sa.Column("steps", sa.Integer(), nullable=False),
        sa.Column("robots", sa.Integer(), nullable=False),
        sa.Column("channels", sa.Integer(), nullable=False),
        sa.Column("meta", sa.JSON(), nullable=False),
        _run_fk("trajectories"),
        sa.PrimaryKeyConstraint("run_id", "generation", "kind", "index",
                                name="pk_trajectories"),
    )

    op.create_table(
        "validations",
        sa.Column("run_id", sa.String(64), nullable=False),
        sa.Column("generation", sa.Integer(), nullable=False),
        sa.Column("summary", sa.JSON(), nullable=False),
        sa.Column("created_at", sa.Double(), nullable=False),
        _run_fk("validations"),
        sa.PrimaryKeyConstraint("run_id", "generation", name="pk_validations"),
    )


def downgrade() -> None:
    for table in ("validations", "trajectories", "workers", "jobs", "individuals",
                  "generations", "runs"):
        op.drop_table(table)
