"""The coordinator's persistence contract (one writer: the coordinator process).

Two implementations honour it: :class:`SQLAlchemyStore` (SQLite in WAL mode by
default, any SQLAlchemy URL) and :class:`MemoryStore`; one contract test
suite (tests/services/test_store_contract.py) runs over both.

Atomicity: :meth:`Store.commit_generation` writes a generation's statistics,
its individuals, the engine state after the tell, the run's progress (and
the job rows given with them) in ONE transaction. A crash leaves either the
whole generation or none of it, which is what makes resume exact.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

__all__ = [
    "CAMPAIGN_STATUSES",
    "FINISHED_STATUSES",
    "JOB_STATES",
    "MAX_TAGS",
    "REQUESTED_STATUSES",
    "RUN_STATUSES",
    "TRAJECTORY_KINDS",
    "CampaignRecord",
    "CampaignRunRecord",
    "CampaignStatus",
    "GenerationRecord",
    "IndividualRecord",
    "JobRecord",
    "JobState",
    "RequestedStatus",
    "RequestedValidationRecord",
    "RunRecord",
    "RunStatus",
    "Store",
    "StoreError",
    "TrajectoryKind",
    "TrajectoryRecord",
    "ValidationRecord",
    "WorkerRecord",
]

RunStatus = Literal["queued", "running", "paused", "cancelled", "finished", "failed"]
RUN_STATUSES: tuple[RunStatus, ...] = get_args(RunStatus)
FINISHED_STATUSES: tuple[RunStatus, ...] = ("finished", "cancelled", "failed")  # a run that is over
JobState = Literal["queued", "running", "done", "requeued", "cancelled"]
JOB_STATES: tuple[JobState, ...] = get_args(JobState)
TrajectoryKind = Literal["best", "validation"]
TRAJECTORY_KINDS: tuple[TrajectoryKind, ...] = get_args(TrajectoryKind)
CampaignStatus = Literal["running", "finished", "cancelled"]
CAMPAIGN_STATUSES: tuple[CampaignStatus, ...] = get_args(CampaignStatus)
MAX_TAGS = 16  # per run; each tag 1..32 characters of letters, digits and . _ : -
RequestedStatus = Literal["running", "finished", "failed"]
REQUESTED_STATUSES: tuple[RequestedStatus, ...] = get_args(RequestedStatus)


class StoreError(RuntimeError):
    """A store operation that cannot be done (unknown run, duplicate generation, ...)."""


@dataclass(frozen=True)
class RunRecord:
    run_id: str
    name: str
    experiment: dict[str, Any]  # the ExperimentConfig as JSON
    seed: int
    status: RunStatus
    created_at: float  # unix seconds
    updated_at: float
    generations_done: int = 0  # committed generations
    engine_state: bytes | None = None  # after the last committed tell (None: not started)
    best_fitness: float | None = None
    message: str = ""  # e.g. the error of a failed run
    tags: list[str] = field(default_factory=list)  # a researcher's labels (set_run_tags)


@dataclass(frozen=True)
class GenerationRecord:
    run_id: str
    generation: int
    best_fitness: float
    mean_fitness: float
    median_fitness: float
    mean_size: float
    best_size: int
    evaluations: int
    seconds: float
    committed_at: float
    extra: dict[str, Any] = field(default_factory=dict)  # diversity, timings, ...


@dataclass(frozen=True)
class IndividualRecord:
    run_id: str
    generation: int
    index: int  # position in the ask list of that generation
    payload: dict[str, Any]  # the genome as JSON
    fitness: float
    metrics: list[dict[str, float]] = field(default_factory=list)  # one per evaluation


@dataclass(frozen=True)
class JobRecord:
    job_id: str
    run_id: str
    generation: int
    attempt: int
    state: JobState
    worker_id: str | None
    lease_deadline: float | None  # unix seconds
    indices: list[int]
    updated_at: float


@dataclass(frozen=True)
class WorkerRecord:
    worker_id: str
    host: str
    processes: int
    joined_at: float
    left_at: float | None
    evaluations: int
    throughput: float  # evaluations per second over its life so far


@dataclass(frozen=True)
class TrajectoryRecord:
    run_id: str
    generation: int
    kind: TrajectoryKind
    index: int  # validation instance, or 0 for the generation's best
    data: bytes  # zlib-compressed float32 [steps, robots, 3] (x, y, sensing)
    shape: tuple[int, int, int]
    meta: dict[str, Any] = field(default_factory=dict)  # instance seed, poses, outcome


@dataclass(frozen=True)
class ValidationRecord:
    run_id: str
    generation: int
    summary: dict[str, Any]  # success_rate, durations, diversity, ...
    created_at: float


@dataclass(frozen=True)
class RequestedValidationRecord:
    """A validation a client asked for (POST /api/runs/{id}/validations): kept, so that a
    restart neither loses a finished one nor forgets one still running."""

    validation_id: str
    run_id: str
    request: dict[str, Any]  # what was asked: instances, and a controller or a generation
    source: str  # what was validated, in words
    status: RequestedStatus
    created_at: float
    finished_at: float | None = None
    result: dict[str, Any] | None = None  # the validation's record once finished
    error: str | None = None  # why it failed


@dataclass(frozen=True)
class CampaignRecord:
    campaign_id: str
    name: str
    config: dict[str, Any]  # the CampaignConfig as JSON (its base experiment written out)
    status: CampaignStatus
    created_at: float  # unix seconds
    updated_at: float
    message: str = ""  # e.g. why it was cancelled


@dataclass(frozen=True)
class CampaignRunRecord:
    campaign_id: str
    cell: int  # the cell's index in the campaign's cells()
    trial: int  # trial s uses seed first_seed + s
    run_id: str


class Store(abc.ABC):
    """Everything the coordinator persists. Methods raise StoreError on misuse."""

    # runs ---------------------------------------------------------------------------
    @abc.abstractmethod
    def create_run(self, run: RunRecord) -> None:
        """Insert a new run (StoreError if the run_id exists)."""

    @abc.abstractmethod
    def get_run(self, run_id: str, *, with_state: bool = True) -> RunRecord:
        """The run (StoreError if unknown); its `engine_state` None unless `with_state`
        (the population's blob is the one large field, and most readers want the rest)."""

    @abc.abstractmethod
    def list_runs(self, status: RunStatus | None = None, *,
                  with_state: bool = True) -> list[RunRecord]:
        """All runs (optionally of one status), oldest first; `with_state` as in get_run."""

    @abc.abstractmethod
    def set_run_status(self, run_id: str, status: RunStatus, message: str = "") -> None:
        """Change a run's status (and message); updates updated_at."""

    @abc.abstractmethod
    def set_run_tags(self, run_id: str, tags: list[str]) -> None:
        """Replace a run's tags (checked: see _checks.check_tags); updated_at unchanged."""

    @abc.abstractmethod
    def delete_run(self, run_id: str) -> None:
        """Remove a run and everything of it (generations, individuals, trajectories,
        validations, requested validations, jobs, its campaign link) in one transaction;
        StoreError if unknown. Workers stay, and so does its campaign, whose (cell, trial) is
        free again."""

    # generations ------------------------------------------------------------------
    @abc.abstractmethod
    def commit_generation(self, generation: GenerationRecord,
                          individuals: list[IndividualRecord], engine_state: bytes,
                          trajectories: list[TrajectoryRecord] | None = None,
                          jobs: list[JobRecord] | None = None) -> None:
        """Atomically store a generation, its individuals, trajectories and the new state.

        Also sets the run's generations_done = generation + 1, engine_state and
        best_fitness, and upserts `jobs` as :meth:`upsert_jobs` does (the
        coordinator's job rows of this generation and of the next one: one
        transaction per generation instead of two). StoreError if the
        generation is not the run's next one (generations are committed in
        order, exactly once); then nothing is written, job rows included.
        """

    @abc.abstractmethod
    def rewind_run(self, run_id: str, generation: int, engine_state: bytes) -> int:
        """Take a run back to before `generation`, in one transaction: its generations
        from `generation` on, with their individuals, trajectories and job rows, deleted;
        generations_done = `generation`, the engine's state `engine_state` (the state
        after generation − 1) and best_fitness that of generation − 1. How many
        generations were deleted. StoreError if the run is unknown or `generation` is
        not in 0..generations_done. (A worker caught lying: services/coordinator.)"""

    @abc.abstractmethod
    def list_generations(self, run_id: str, since: int = 0) -> list[GenerationRecord]:
        """Generations with number >= since, in order."""

    @abc.abstractmethod
    def list_individuals(self, run_id: str, generation: int) -> list[IndividualRecord]:
        """The individuals evaluated in a generation, by index."""

    # trajectories and validations -------------------------------------------------
    @abc.abstractmethod
    def add_trajectories(self, trajectories: list[TrajectoryRecord]) -> None:
        """Store trajectories (replacing any with the same run, generation, kind, index)."""

    @abc.abstractmethod
    def list_trajectories(self, run_id: str, generation: int | None = None,
                          kind: str | None = None) -> list[TrajectoryRecord]:
        """Trajectories of a run, filtered."""

    @abc.abstractmethod
    def add_validation(self, validation: ValidationRecord) -> None:
        """Store a validation summary (replacing one for the same run and generation)."""

    @abc.abstractmethod
    def list_validations(self, run_id: str | None = None) -> list[ValidationRecord]:
        """A run's validations, by generation (None: every run's, by run then generation)."""

    @abc.abstractmethod
    def put_requested_validation(self, record: RequestedValidationRecord) -> None:
        """Insert or replace (by validation_id) a requested validation of a known run."""

    @abc.abstractmethod
    def list_requested_validations(self, run_id: str | None = None
                                   ) -> list[RequestedValidationRecord]:
        """A run's requested validations, oldest first (None: every run's)."""

    # campaigns --------------------------------------------------------------------
    @abc.abstractmethod
    def create_campaign(self, campaign: CampaignRecord) -> None:
        """Insert a new campaign (StoreError if the campaign_id exists)."""

    @abc.abstractmethod
    def get_campaign(self, campaign_id: str) -> CampaignRecord:
        """The campaign (StoreError if unknown)."""

    @abc.abstractmethod
    def list_campaigns(self, status: CampaignStatus | None = None) -> list[CampaignRecord]:
        """All campaigns (optionally of one status), oldest first."""

    @abc.abstractmethod
    def set_campaign_status(self, campaign_id: str, status: CampaignStatus,
                            message: str = "") -> None:
        """Change a campaign's status (and message); updates updated_at. StoreError if
        the campaign is unknown or the status is not one of CAMPAIGN_STATUSES."""

    @abc.abstractmethod
    def add_campaign_run(self, record: CampaignRunRecord) -> None:
        """Record that a run is the (cell, trial) of a campaign.

        StoreError, and nothing written, if the campaign or the run is unknown,
        if that (campaign, cell, trial) already has a run, or if the run
        already belongs to a campaign (this one or another). The checks and
        the insert are one transaction.
        """

    @abc.abstractmethod
    def list_campaign_runs(self, campaign_id: str) -> list[CampaignRunRecord]:
        """A campaign's runs, by (trial, cell): the order they are submitted in
        (StoreError if the campaign is unknown)."""

    @abc.abstractmethod
    def campaign_of_run(self, run_id: str) -> CampaignRunRecord | None:
        """The campaign link of a run (None: in no campaign, or no such run)."""

    @abc.abstractmethod
    def delete_campaign(self, campaign_id: str) -> None:
        """Remove a campaign and its run links in one transaction; the runs themselves
        stay, in no campaign. StoreError if unknown."""

    # jobs and workers (observability) ---------------------------------------------
    @abc.abstractmethod
    def upsert_jobs(self, jobs: list[JobRecord]) -> None:
        """Insert or update jobs by job_id."""

    @abc.abstractmethod
    def list_jobs(self, run_id: str, generation: int | None = None) -> list[JobRecord]:
        """Jobs of a run (optionally one generation)."""

    @abc.abstractmethod
    def drop_unfinished_jobs(self, run_id: str) -> int:
        """Delete a run's job rows that are not "done"; returns how many.

        Called when a run loop starts (after a crash or a pause, the generation
        in progress is dispatched again under new job ids) and when it ends, so
        the rows left describe each committed generation's jobs once.
        """

    @abc.abstractmethod
    def upsert_worker(self, worker: WorkerRecord) -> None:
        """Insert or update a worker by worker_id."""

    @abc.abstractmethod
    def list_workers(self, live_only: bool = False) -> list[WorkerRecord]:
        """Workers (live_only: left_at is None), by join time."""

    @abc.abstractmethod
    def close_open_workers(self, left_at: float) -> list[str]:
        """Set `left_at` on every worker row that has none, in one transaction; their ids.

        A coordinator calls it as it starts, before any worker can reach it: with one
        writer, every row still open then was left so by a coordinator that did not stop
        (a kill -9 writes no `left_at`), and its workers are not this coordinator's.
        """

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release connections."""
