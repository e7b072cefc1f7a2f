"""The in-memory store: dicts behind a lock, for tests and `--db memory` runs.

Everything is copied on the way in and out, so a caller mutating a payload
or metrics list after a commit (or after a read) cannot change what is
stored, exactly as with a database. The JSON fields (payload, metrics,
experiment, config, extra, summary, meta, indices) are copied through a JSON round
trip: it is 5-10x faster than copy.deepcopy, and it gives what the SQL store
gives (tuples come back as lists, a non-JSON value is refused on write).
The other fields are immutable (str, int, float, bytes, shape tuple).
"""

from __future__ import annotations

import dataclasses
import json
import threading
import time
from typing import Any, TypeVar

from services.store._checks import (
    check_campaign_run,
    check_campaign_status,
    check_generation_batch,
    check_jobs,
    check_requested,
    check_rewind,
    check_status,
    check_tags,
    check_trajectories,
    run_best,
    run_in_a_campaign,
    slot_taken,
    wrong_generation,
)
from services.store._interface import (
    CampaignRecord,
    CampaignRunRecord,
    CampaignStatus,
    GenerationRecord,
    IndividualRecord,
    JobRecord,
    RequestedValidationRecord,
    RunRecord,
    RunStatus,
    Store,
    StoreError,
    TrajectoryRecord,
    ValidationRecord,
    WorkerRecord,
)

__all__ = ["MemoryStore"]

T = TypeVar("T")
_TrajectoryKey = tuple[str, int, str, int]
_SlotKey = tuple[str, int, int]  # (campaign_id, cell, trial)


def _json(value: Any) -> Any:
    try:
        return json.loads(json.dumps(value))
    except (TypeError, ValueError) as exc:
        raise StoreError(f"not JSON-serialisable: {exc}") from exc


def _record(rec: T) -> T:
    """A record whose JSON fields are fresh copies (and bytes fields real bytes)."""
    changes = {k: _json(v) if isinstance(v, dict | list) else bytes(v)
               for k, v in vars(rec).items() if isinstance(v, dict | list | bytearray)}
    return dataclasses.replace(rec, **changes) if changes else rec  # type: ignore[type-var]


def _stateless(run: RunRecord, with_state: bool) -> RunRecord:
    return run if with_state else dataclasses.replace(run, engine_state=None)


def _copy(value: T) -> T:
    """A record, or a list of records, detached from the caller's objects."""
    if isinstance(value, list):
        return [_record(r) for r in value]  # type: ignore[return-value]
    return _record(value)


def _shape(t: TrajectoryRecord) -> tuple[int, int, int]:
    steps, robots, channels = (int(n) for n in t.shape)
    return steps, robots, channels


class MemoryStore(Store):
    """A :class:`Store` in this process's memory (lost when it exits)."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._runs: dict[str, RunRecord] = {}
        self._generations: dict[str, list[GenerationRecord]] = {}
        self._individuals: dict[tuple[str, int], list[IndividualRecord]] = {}
        self._trajectories: dict[_TrajectoryKey, TrajectoryRecord] = {}
        self._validations: dict[tuple[str, int], ValidationRecord] = {}
        self._requested: dict[str, RequestedValidationRecord] = {}
        self._jobs: dict[str, JobRecord] = {}
        self._workers: dict[str, WorkerRecord] = {}
        self._campaigns: dict[str, CampaignRecord] = {}
        self._campaign_runs: dict[_SlotKey, CampaignRunRecord] = {}
        self._campaign_of: dict[str, _SlotKey] = {}  # run_id -> its slot

    def _run(self, run_id: str) -> RunRecord:
        try:
            return self._runs[run_id]
        except KeyError:
            raise StoreError(f"unknown run {run_id}") from None

    def _campaign(self, campaign_id: str) -> CampaignRecord:
        try:
            return self._campaigns[campaign_id]
        except KeyError:
            raise StoreError(f"unknown campaign {campaign_id}") from None

    # runs ---------------------------------------------------------------------------
    def create_run(self, run: RunRecord) -> None:
        check_status(run.status)
        with self._lock:
            if run.run_id in self._runs:
                raise StoreError(f"run {run.run_id} exists")
            self._runs[run.run_id] = _copy(run)
            self._generations[run.run_id] = []

    def get_run(self, run_id: str, *, with_state: bool = True) -> RunRecord:
        with self._lock:
            return _stateless(_copy(self._run(run_id)), with_state)

    def list_runs(self, status: RunStatus | None = None, *,
                  with_state: bool = True) -> list[RunRecord]:
        if status is not None:
            check_status(status)
        with self._lock:
            runs = [r for r in self._runs.values() if status is None or r.status == status]
            return [_stateless(r, with_state)
                    for r in _copy(sorted(runs, key=lambda r: (r.created_at, r.run_id)))]

    def set_run_status(self, run_id: str, status: RunStatus, message: str = "") -> None:
        check_status(status)
        with self._lock:
            run = self._run(run_id)
            self._runs[run_id] = dataclasses.replace(run, status=status, message=message,
                                                     updated_at=time.time())

    def set_run_tags(self, run_id: str, tags: list[str]) -> None:
        tags = check_tags(tags)
        with self._lock:
            self._runs[run_id] = dataclasses.replace(self._run(run_id), tags=tags)

    def delete_run(self, run_id: str) -> None:
        with self._lock:
            self._run(run_id)
            del self._runs[run_id]
            self._generations.pop(run_id, None)
            for ikey in [k for k in self._individuals if k[0] == run_id]:
                del self._individuals[ikey]
            for tkey in [k for k in self._trajectories if k[0] == run_id]:
                del self._trajectories[tkey]
            for vkey in [k for k in self._validations if k[0] == run_id]:
                del self._validations[vkey]
            for rid in [k for k, r in self._requested.items() if r.run_id == run_id]:
                del self._requested[rid]
            for job_id in [j for j, rec in self._jobs.items() if rec.run_id == run_id]:
                del self._jobs[job_id]
            slot = self._campaign_of.pop(run_id, None)
            if slot is not None:
                del self._campaign_runs[slot]

    # generations ------------------------------------------------------------------
    def commit_generation(self, generation: GenerationRecord,
                          individuals: list[IndividualRecord], engine_state: bytes,
                          trajectories: list[TrajectoryRecord] | None = None,
                          jobs: list[JobRecord] | None = None) -> None:
        g = generation
        trajectories, jobs = list(trajectories or []), list(jobs or [])
        check_generation_batch(g, individuals, trajectories)
        check_jobs(jobs)
        with self._lock:  # every check before the first write: all or nothing
            run = self._run(g.run_id)
            if g.generation != run.generations_done:
                raise wrong_generation(g.run_id, g.generation, run.generations_done)
            for j in jobs:
                self._run(j.run_id)
            self._put_jobs(jobs)
            self._generations[g.run_id].append(_copy(g))
            self._individuals[(g.run_id, g.generation)] = _copy(
                sorted(individuals, key=lambda i: i.index))
            self._put_trajectories(trajectories)
            self._runs[g.run_id] = dataclasses.replace(
                run, generations_done=g.generation + 1, engine_state=bytes(engine_state),
                best_fitness=run_best(g), updated_at=time.time())

    def rewind_run(self, run_id: str, generation: int, engine_state: bytes) -> int:
        with self._lock:
            run = self._run(run_id)
            check_rewind(run_id, generation, run.generations_done)
            gens = self._generations.get(run_id, [])
            kept = [g for g in gens if g.generation < generation]
            self._generations[run_id] = kept
            for ikey in [k for k in self._individuals if k[0] == run_id and k[1] >= generation]:
                del self._individuals[ikey]
            for tkey in [k for k in self._trajectories
                         if k[0] == run_id and k[1] >= generation]:
                del self._trajectories[tkey]
            for job_id in [j for j, rec in self._jobs.items()
                           if rec.run_id == run_id and rec.generation >= generation]:
                del self._jobs[job_id]
            self._runs[run_id] = dataclasses.replace(
                run, generations_done=generation, engine_state=bytes(engine_state),
                best_fitness=run_best(kept[-1]) if kept else None, updated_at=time.time())
            return len(gens) - len(kept)

    def list_generations(self, run_id: str, since: int = 0) -> list[GenerationRecord]:
        with self._lock:
            gens = self._generations.get(run_id, [])
            return _copy([g for g in gens if g.generation >= since])

    def list_individuals(self, run_id: str, generation: int) -> list[IndividualRecord]:
        with self._lock:
            return _copy(self._individuals.get((run_id, generation), []))

    # trajectories and validations -------------------------------------------------
    def _put_trajectories(self, trajectories: list[TrajectoryRecord]) -> None:
        for t in trajectories:
            self._trajectories[(t.run_id, t.generation, t.kind, t.index)] = _copy(
                dataclasses.replace(t, data=bytes(t.data), shape=_shape(t)))

    def add_trajectories(self, trajectories: list[TrajectoryRecord]) -> None:
        check_trajectories(trajectories)
        with self._lock:
            for t in trajectories:
                self._run(t.run_id)
            self._put_trajectories(trajectories)

    def list_trajectories(self, run_id: str, generation: int | None = None,
                          kind: str | None = None) -> list[TrajectoryRecord]:
        with self._lock:
            found = [t for (r, g, k, _), t in sorted(self._trajectories.items())
                     if r == run_id and generation in (None, g) and kind in (None, k)]
            return _copy(found)

    def add_validation(self, validation: ValidationRecord) -> None:
        with self._lock:
            self._run(validation.run_id)
            self._validations[(validation.run_id, validation.generation)] = _copy(validation)

    def list_validations(self, run_id: str | None = None) -> list[ValidationRecord]:
        with self._lock:
            return _copy([v for (r, _), v in sorted(self._validations.items())
                          if run_id in (None, r)])

    def put_requested_validation(self, record: RequestedValidationRecord) -> None:
        check_requested(record)
        with self._lock:
            self._run(record.run_id)
            self._requested[record.validation_id] = _copy(record)

    def list_requested_validations(self, run_id: str | None = None
                                   ) -> list[RequestedValidationRecord]:
        with self._lock:
            found = [r for r in self._requested.values() if run_id in (None, r.run_id)]
            return _copy(sorted(found, key=lambda r: (r.created_at, r.validation_id)))

    # campaigns --------------------------------------------------------------------
    def create_campaign(self, campaign: CampaignRecord) -> None:
        check_campaign_status(campaign.status)
        with self._lock:
            if campaign.campaign_id in self._campaigns:
                raise StoreError(f"campaign {campaign.campaign_id} exists")
            self._campaigns[campaign.campaign_id] = _copy(campaign)

    def get_campaign(self, campaign_id: str) -> CampaignRecord:
        with self._lock:
            return _copy(self._campaign(campaign_id))

    def list_campaigns(self, status: CampaignStatus | None = None) -> list[CampaignRecord]:
        if status is not None:
            check_campaign_status(status)
        with self._lock:
            found = [c for c in self._campaigns.values() if status is None or c.status == status]
            return _copy(sorted(found, key=lambda c: (c.created_at, c.campaign_id)))

    def set_campaign_status(self, campaign_id: str, status: CampaignStatus,
                            message: str = "") -> None:
        check_campaign_status(status)
        with self._lock:
            campaign = self._campaign(campaign_id)
            self._campaigns[campaign_id] = dataclasses.replace(
                campaign, status=status, message=message, updated_at=time.time())

    def add_campaign_run(self, record: CampaignRunRecord) -> None:
        check_campaign_run(record)
        slot = (record.campaign_id, record.cell, record.trial)
        with self._lock:  # every check before the write, under the lock
            self._campaign(record.campaign_id)
            self._run(record.run_id)
            if slot in self._campaign_runs:
                raise slot_taken(record, self._campaign_runs[slot].run_id)
            if record.run_id in self._campaign_of:
                raise run_in_a_campaign(record.run_id,
                                        self._campaign_runs[self._campaign_of[record.run_id]])
            self._campaign_runs[slot] = _copy(record)
            self._campaign_of[record.run_id] = slot

    def list_campaign_runs(self, campaign_id: str) -> list[CampaignRunRecord]:
        with self._lock:
            self._campaign(campaign_id)
            found = [r for (c, _, _), r in self._campaign_runs.items() if c == campaign_id]
            return _copy(sorted(found, key=lambda r: (r.trial, r.cell)))

    def campaign_of_run(self, run_id: str) -> CampaignRunRecord | None:
        with self._lock:
            slot = self._campaign_of.get(run_id)
            return None if slot is None else _copy(self._campaign_runs[slot])

    def delete_campaign(self, campaign_id: str) -> None:
        with self._lock:
            self._campaign(campaign_id)
            del self._campaigns[campaign_id]
            for slot in [k for k in self._campaign_runs if k[0] == campaign_id]:
                del self._campaign_of[self._campaign_runs.pop(slot).run_id]

    # jobs and workers -------------------------------------------------------------
    def upsert_jobs(self, jobs: list[JobRecord]) -> None:
        check_jobs(jobs)
        with self._lock:
            for j in jobs:
                self._run(j.run_id)
            self._put_jobs(jobs)

    def _put_jobs(self, jobs: list[JobRecord]) -> None:
        for j in jobs:
            self._jobs[j.job_id] = _copy(j)

    def drop_unfinished_jobs(self, run_id: str) -> int:
        with self._lock:
            self._run(run_id)
            gone = [k for k, j in self._jobs.items() if j.run_id == run_id and j.state != "done"]
            for k in gone:
                del self._jobs[k]
            return len(gone)

    def list_jobs(self, run_id: str, generation: int | None = None) -> list[JobRecord]:
        with self._lock:
            found = [j for j in self._jobs.values()
                     if j.run_id == run_id and generation in (None, j.generation)]
            return _copy(sorted(found, key=lambda j: (j.generation, j.job_id)))

    def upsert_worker(self, worker: WorkerRecord) -> None:
        with self._lock:
            self._workers[worker.worker_id] = _copy(worker)

    def list_workers(self, live_only: bool = False) -> list[WorkerRecord]:
        with self._lock:
            found = [w for w in self._workers.values() if not live_only or w.left_at is None]
            return _copy(sorted(found, key=lambda w: (w.joined_at, w.worker_id)))

    def close_open_workers(self, left_at: float) -> list[str]:
        with self._lock:
            open_ids = sorted(k for k, w in self._workers.items() if w.left_at is None)
            for k in open_ids:
                self._workers[k] = dataclasses.replace(self._workers[k], left_at=left_at)
            return open_ids
