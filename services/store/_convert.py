"""Records ↔ table rows for the SQLAlchemy store (plain dicts for bulk statements)."""

from __future__ import annotations

from typing import Any

from services.store._interface import (
    CampaignRecord,
    CampaignRunRecord,
    GenerationRecord,
    IndividualRecord,
    JobRecord,
    RequestedValidationRecord,
    RunRecord,
    TrajectoryRecord,
    ValidationRecord,
    WorkerRecord,
)
from services.store._models import (
    CampaignRow,
    CampaignRunRow,
    GenerationRow,
    IndividualRow,
    JobRow,
    RequestedValidationRow,
    RunRow,
    TrajectoryRow,
    ValidationRow,
    WorkerRow,
)

__all__ = [
    "campaign_of", "campaign_row", "campaign_run_of", "campaign_run_row", "generation_of",
    "generation_row", "individual_of", "individual_row", "job_of", "job_row", "requested_of",
    "requested_row", "run_of", "run_row", "trajectory_of", "trajectory_row", "validation_of",
    "validation_row", "worker_of", "worker_row",
]


def _fields(record: Any) -> dict[str, Any]:
    # Shallow on purpose: JSON values are serialised on insert, never kept.
    return dict(record.__dict__)


def run_row(r: RunRecord) -> dict[str, Any]:
    return _fields(r)


def run_of(row: RunRow, with_state: bool = True) -> RunRecord:
    """The record of `row`; its engine_state None unless `with_state` (not loaded then)."""
    return RunRecord(run_id=row.run_id, name=row.name, experiment=row.experiment, seed=row.seed,
                     status=row.status,  # type: ignore[arg-type]
                     created_at=row.created_at, updated_at=row.updated_at,
                     generations_done=row.generations_done,
                     engine_state=row.engine_state if with_state else None,
                     best_fitness=row.best_fitness, message=row.message,
                     tags=list(row.tags or []))


def generation_row(g: GenerationRecord) -> dict[str, Any]:
    return _fields(g)


def generation_of(row: GenerationRow) -> GenerationRecord:
    return GenerationRecord(run_id=row.run_id, generation=row.generation,
                            best_fitness=row.best_fitness, mean_fitness=row.mean_fitness,
                            median_fitness=row.median_fitness, mean_size=row.mean_size,
                            best_size=row.best_size, evaluations=row.evaluations,
                            seconds=row.seconds, committed_at=row.committed_at, extra=row.extra)


def individual_row(i: IndividualRecord) -> dict[str, Any]:
    return _fields(i)


def individual_of(row: IndividualRow) -> IndividualRecord:
    return IndividualRecord(run_id=row.run_id, generation=row.generation, index=row.index,
                            payload=row.payload, fitness=row.fitness, metrics=row.metrics)


def job_row(j: JobRecord) -> dict[str, Any]:
    return _fields(j)


def job_of(row: JobRow) -> JobRecord:
    return JobRecord(job_id=row.job_id, run_id=row.run_id, generation=row.generation,
                     attempt=row.attempt, state=row.state,  # type: ignore[arg-type]
                     worker_id=row.worker_id, lease_deadline=row.lease_deadline,
                     indices=row.indices, updated_at=row.updated_at)


def worker_row(w: WorkerRecord) -> dict[str, Any]:
    return _fields(w)


def worker_of(row: WorkerRow) -> WorkerRecord:
    return WorkerRecord(worker_id=row.worker_id, host=row.host, processes=row.processes,
                        joined_at=row.joined_at, left_at=row.left_at,
                        evaluations=row.evaluations, throughput=row.throughput)


def trajectory_row(t: TrajectoryRecord) -> dict[str, Any]:
    steps, robots, channels = (int(n) for n in t.shape)
    return {"run_id": t.run_id, "generation": t.generation, "kind": t.kind, "index": t.index,
            "data": bytes(t.data), "steps": steps, "robots": robots, "channels": channels,
            "meta": t.meta}


def trajectory_of(row: TrajectoryRow) -> TrajectoryRecord:
    return TrajectoryRecord(run_id=row.run_id, generation=row.generation,
                            kind=row.kind,  # type: ignore[arg-type]
                            index=row.index, data=row.data,
                            shape=(row.steps, row.robots, row.channels), meta=row.meta)


def validation_row(v: ValidationRecord) -> dict[str, Any]:
    return _fields(v)


def validation_of(row: ValidationRow) -> ValidationRecord:
    return ValidationRecord(run_id=row.run_id, generation=row.generation, summary=row.summary,
                            created_at=row.created_at)


def requested_row(r: RequestedValidationRecord) -> dict[str, Any]:
    return _fields(r)


def requested_of(row: RequestedValidationRow) -> RequestedValidationRecord:
    return RequestedValidationRecord(
        validation_id=row.validation_id, run_id=row.run_id, request=row.request,
        source=row.source, status=row.status,  # type: ignore[arg-type]
        created_at=row.created_at, finished_at=row.finished_at, result=row.result,
        error=row.error)


def campaign_row(c: CampaignRecord) -> dict[str, Any]:
    return _fields(c)


def campaign_of(row: CampaignRow) -> CampaignRecord:
    return CampaignRecord(campaign_id=row.campaign_id, name=row.name, config=row.config,
                          status=row.status,  # type: ignore[arg-type]
                          created_at=row.created_at, updated_at=row.updated_at,
                          message=row.message)


def campaign_run_row(r: CampaignRunRecord) -> dict[str, Any]:
    return _fields(r)


def campaign_run_of(row: CampaignRunRow) -> CampaignRunRecord:
    return CampaignRunRecord(campaign_id=row.campaign_id, cell=row.cell, trial=row.trial,
                             run_id=row.run_id)
