"""ORM tables of the SQLAlchemy store (the schema that migrations/ creates).

One row class per record of :mod:`services.store._interface`. Composite
primary keys follow how the coordinator reads: a run's generations by number,
a generation's individuals by ask index, a campaign's runs by (cell, trial).
JSON columns hold what the coordinator never queries inside (genomes,
metrics, experiment and campaign configs); binary columns hold what must
come back byte for byte (engine state, zlib-compressed trajectories).

Changing anything here needs a new revision in migrations/versions/ (a test
compares the migrated schema with these models).
"""

from __future__ import annotations

import math
from typing import Any

from sqlalchemy import (
    JSON,
    Double,
    ForeignKey,
    ForeignKeyConstraint,
    Index,
    Integer,
    LargeBinary,
    MetaData,
    String,
    Text,
    text,
)
from sqlalchemy.engine import Dialect
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column
from sqlalchemy.types import TypeDecorator

__all__ = [
    "Base",
    "CampaignRow",
    "CampaignRunRow",
    "GenerationRow",
    "IndividualRow",
    "JobRow",
    "NanFloat",
    "RequestedValidationRow",
    "RunRow",
    "TrajectoryRow",
    "ValidationRow",
    "WorkerRow",
]

# Named constraints, so later migrations can alter them on every backend.
_NAMING = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


class Base(DeclarativeBase):
    """Declarative base with a naming convention for constraints."""

    metadata = MetaData(naming_convention=_NAMING)


class NanFloat(TypeDecorator[float]):
    """A double that keeps NaN: SQLite turns NaN into NULL, so NULL reads back as NaN.

    Used for the non-optional float fields (fitness, generation statistics),
    where NULL has no other meaning. inf and -inf are stored as they are.
    """

    impl = Double
    cache_ok = True

    def process_bind_param(self, value: Any, dialect: Dialect) -> float | None:
        return None if value is None or math.isnan(value) else float(value)

    def process_result_value(self, value: Any, dialect: Dialect) -> float:
        return math.nan if value is None else float(value)


def _run_fk() -> ForeignKey:
    return ForeignKey("runs.run_id", ondelete="CASCADE")


class RunRow(Base):
    __tablename__ = "runs"

    run_id: Mapped[str] = mapped_column(String(64), primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    experiment: Mapped[dict[str, Any]] = mapped_column(JSON)
    seed: Mapped[int] = mapped_column(Integer)
    status: Mapped[str] = mapped_column(String(16), index=True)
    created_at: Mapped[float] = mapped_column(Double, index=True)
    updated_at: Mapped[float] = mapped_column(Double)
    generations_done: Mapped[int] = mapped_column(Integer)
    engine_state: Mapped[bytes | None] = mapped_column(LargeBinary, nullable=True)
    best_fitness: Mapped[float | None] = mapped_column(Double, nullable=True)
    message: Mapped[str] = mapped_column(Text)
    tags: Mapped[list[str]] = mapped_column(JSON, server_default=text("'[]'"))


class GenerationRow(Base):
    __tablename__ = "generations"

    run_id: Mapped[str] = mapped_column(String(64), _run_fk(), primary_key=True)
    generation: Mapped[int] = mapped_column(Integer, primary_key=True)
    best_fitness: Mapped[float] = mapped_column(NanFloat, nullable=True)
    mean_fitness: Mapped[float] = mapped_column(NanFloat, nullable=True)
    median_fitness: Mapped[float] = mapped_column(NanFloat, nullable=True)
    mean_size: Mapped[float] = mapped_column(NanFloat, nullable=True)
    best_size: Mapped[int] = mapped_column(Integer)
    evaluations: Mapped[int] = mapped_column(Integer)
    seconds: Mapped[float] = mapped_column(Double)
    committed_at: Mapped[float] = mapped_column(Double)
    extra: Mapped[dict[str, Any]] = mapped_column(JSON)


class IndividualRow(Base):
    __tablename__ = "individuals"
    __table_args__ = (
        ForeignKeyConstraint(["run_id", "generation"],
                             ["generations.run_id", "generations.generation"],
                             ondelete="CASCADE"),
    )

    run_id: Mapped[str] = mapped_column(String(64), primary_key=True)
    generation: Mapped[int] = mapped_column(Integer, primary_key=True)
    index: Mapped[int] = mapped_column(Integer, primary_key=True)
    payload: Mapped[dict[str, Any]] = mapped_column(JSON)
    fitness: Mapped[float] = mapped_column(NanFloat, nullable=True)
    metrics: Mapped[list[dict[str, float]]] = mapped_column(JSON)


class JobRow(Base):
    __tablename__ = "jobs"
    __table_args__ = (Index("ix_jobs_run_generation", "run_id", "generation"),)

    job_id: Mapped[str] = mapped_column(String(128), primary_key=True)
    run_id: Mapped[str] = mapped_column(String(64), _run_fk())
    generation: Mapped[int] = mapped_column(Integer)
    attempt: Mapped[int] = mapped_column(Integer)
    state: Mapped[str] = mapped_column(String(16))
    worker_id: Mapped[str | None] = mapped_column(String(128), nullable=True)
    lease_deadline: Mapped[float | None] = mapped_column(Double, nullable=True)
    indices: Mapped[list[int]] = mapped_column(JSON)
    updated_at: Mapped[float] = mapped_column(Double)


class WorkerRow(Base):
    __tablename__ = "workers"

    worker_id: Mapped[str] = mapped_column(String(128), primary_key=True)
    host: Mapped[str] = mapped_column(String(255))
    processes: Mapped[int] = mapped_column(Integer)
    joined_at: Mapped[float] = mapped_column(Double, index=True)
    left_at: Mapped[float | None] = mapped_column(Double, nullable=True)
    evaluations: Mapped[int] = mapped_column(Integer)
    throughput: Mapped[float] = mapped_column(Double)


class TrajectoryRow(Base):
    __tablename__ = "trajectories"

    run_id: Mapped[str] = mapped_column(String(64), _run_fk(), primary_key=True)
    generation: Mapped[int] = mapped_column(Integer, primary_key=True)
    kind: Mapped[str] = mapped_column(String(16), primary_key=True)
    index: Mapped[int] = mapped_column(Integer, primary_key=True)
    data: Mapped[bytes] = mapped_column(LargeBinary)
    steps: Mapped[int] = mapped_column(Integer)
    robots: Mapped[int] = mapped_column(Integer)
    channels: Mapped[int] = mapped_column(Integer)
    meta: Mapped[dict[str, Any]] = mapped_column(JSON)


class ValidationRow(Base):
    __tablename__ = "validations"

    run_id: Mapped[str] = mapped_column(String(64), _run_fk(), primary_key=True)
    generation: Mapped[int] = mapped_column(Integer, primary_key=True)
    summary: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[float] = mapped_column(Double)


class RequestedValidationRow(Base):
    __tablename__ = "requested_validations"
    __table_args__ = (Index("ix_requested_validations_run_created", "run_id", "created_at"),)

    validation_id: Mapped[str] = mapped_column(String(64), primary_key=True)
    run_id: Mapped[str] = mapped_column(String(64), _run_fk())
    request: Mapped[dict[str, Any]] = mapped_column(JSON)
    source: Mapped[str] = mapped_column(Text)
    status: Mapped[str] = mapped_column(String(16))
    created_at: Mapped[float] = mapped_column(Double)
    finished_at: Mapped[float | None] = mapped_column(Double, nullable=True)
    result: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)
    error: Mapped[str | None] = mapped_column(Text, nullable=True)


class CampaignRow(Base):
    __tablename__ = "campaigns"

    campaign_id: Mapped[str] = mapped_column(String(64), primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    config: Mapped[dict[str, Any]] = mapped_column(JSON)
    status: Mapped[str] = mapped_column(String(16), index=True)
    created_at: Mapped[float] = mapped_column(Double, index=True)
    updated_at: Mapped[float] = mapped_column(Double)
    message: Mapped[str] = mapped_column(Text)


class CampaignRunRow(Base):
    """Which run is which (cell, trial) of a campaign: one run per slot, one slot per run."""

    __tablename__ = "campaign_runs"

    campaign_id: Mapped[str] = mapped_column(
        String(64), ForeignKey("campaigns.campaign_id", ondelete="CASCADE"), primary_key=True)
    cell: Mapped[int] = mapped_column(Integer, primary_key=True)
    trial: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[str] = mapped_column(String(64), _run_fk(), unique=True)
