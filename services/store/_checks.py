"""Argument checks shared by both stores, so they reject the same misuse the same way."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable
from typing import TypeVar

from services.store._interface import (
    CAMPAIGN_STATUSES,
    JOB_STATES,
    MAX_TAGS,
    REQUESTED_STATUSES,
    RUN_STATUSES,
    TRAJECTORY_KINDS,
    CampaignRunRecord,
    CampaignStatus,
    GenerationRecord,
    IndividualRecord,
    JobRecord,
    RequestedValidationRecord,
    RunStatus,
    StoreError,
    TrajectoryRecord,
)

__all__ = ["TAG_PATTERN", "check_campaign_run", "check_campaign_status",
           "check_generation_batch", "check_jobs", "check_requested", "check_rewind",
           "check_status", "check_tags", "check_trajectories", "last_by_key", "run_best",
           "run_in_a_campaign", "slot_taken", "wrong_generation"]

K = TypeVar("K")
V = TypeVar("V")


def check_status(status: str) -> RunStatus:
    """The status itself, or StoreError naming the allowed ones."""
    if status not in RUN_STATUSES:
        raise StoreError(f"run status {status!r} is not one of {', '.join(RUN_STATUSES)}")
    return status


TAG_PATTERN = r"^[A-Za-z0-9._:-]{1,32}$"
_TAG = re.compile(TAG_PATTERN)


def check_tags(tags: list[str]) -> list[str]:
    """The tags without repeats (first kept), or StoreError saying what a tag may be."""
    out = list(dict.fromkeys(tags))
    bad = [t for t in out if not isinstance(t, str) or not _TAG.match(t)]
    if bad:
        raise StoreError(f"tag {bad[0]!r} is not 1..32 letters, digits or . _ : -")
    if len(out) > MAX_TAGS:
        raise StoreError(f"{len(out)} tags: at most {MAX_TAGS} per run")
    return out


def check_requested(record: RequestedValidationRecord) -> None:
    if record.status not in REQUESTED_STATUSES:
        raise StoreError(f"requested validation status {record.status!r} is not one of "
                         f"{', '.join(REQUESTED_STATUSES)}")


def check_campaign_status(status: str) -> CampaignStatus:
    """The status itself, or StoreError naming the allowed ones."""
    if status not in CAMPAIGN_STATUSES:
        raise StoreError(f"campaign status {status!r} is not one of "
                         f"{', '.join(CAMPAIGN_STATUSES)}")
    return status


def check_campaign_run(record: CampaignRunRecord) -> None:
    """A campaign link names a cell index and a trial number, both from 0."""
    if record.cell < 0 or record.trial < 0:
        raise StoreError(f"campaign {record.campaign_id}: cell {record.cell} trial "
                         f"{record.trial} of run {record.run_id}: cell and trial start at 0")


def slot_taken(record: CampaignRunRecord, run_id: str) -> StoreError:
    """The error for a (campaign, cell, trial) that already has its run."""
    return StoreError(f"campaign {record.campaign_id}: cell {record.cell} trial "
                      f"{record.trial} already has run {run_id}")


def run_in_a_campaign(run_id: str, link: CampaignRunRecord) -> StoreError:
    """The error for a run that is already some campaign's (cell, trial)."""
    return StoreError(f"run {run_id} already belongs to campaign {link.campaign_id} "
                      f"(cell {link.cell} trial {link.trial})")


def check_trajectories(trajectories: Iterable[TrajectoryRecord]) -> None:
    """Every trajectory has a known kind and a 3-axis shape (steps, robots, channels)."""
    for t in trajectories:
        if t.kind not in TRAJECTORY_KINDS:
            raise StoreError(f"trajectory kind {t.kind!r} is not one of best, validation")
        if len(t.shape) != 3:
            raise StoreError(f"trajectory shape {t.shape!r} must be (steps, robots, channels)")


def check_jobs(jobs: Iterable[JobRecord]) -> None:
    """Every job state is one the coordinator knows."""
    for j in jobs:
        if j.state not in JOB_STATES:
            raise StoreError(f"job {j.job_id}: state {j.state!r} is not one of "
                             f"{', '.join(JOB_STATES)}")


def check_generation_batch(generation: GenerationRecord, individuals: list[IndividualRecord],
                           trajectories: list[TrajectoryRecord]) -> None:
    """Individuals and trajectories belong to the generation; indices are unique."""
    key = (generation.run_id, generation.generation)
    for ind in individuals:
        if (ind.run_id, ind.generation) != key:
            raise StoreError(f"individual {ind.index} of run {ind.run_id} generation "
                             f"{ind.generation} committed with generation {key[1]} of {key[0]}")
    if len({ind.index for ind in individuals}) != len(individuals):
        raise StoreError(f"duplicate individual index in generation {key[1]} of run {key[0]}")
    for t in trajectories:
        if (t.run_id, t.generation) != key:
            raise StoreError(f"trajectory of run {t.run_id} generation {t.generation} "
                             f"committed with generation {key[1]} of {key[0]}")
    check_trajectories(trajectories)


def wrong_generation(run_id: str, generation: int, done: int) -> StoreError:
    """The error for a gap or a repeat: generations are committed in order, once."""
    return StoreError(f"run {run_id}: generation {generation} is not the next one "
                      f"({done} committed, next is {done})")


def check_rewind(run_id: str, generation: int, done: int) -> None:
    """A rewind goes back to a generation in 0..done (done: the run's generations_done)."""
    if not 0 <= generation <= done:
        raise StoreError(f"run {run_id}: cannot go back to generation {generation} "
                         f"({done} committed)")


def run_best(generation: GenerationRecord) -> float | None:
    """The run's best_fitness after a commit: the generation's best (None for NaN)."""
    best = float(generation.best_fitness)
    return None if math.isnan(best) else best


def last_by_key(items: Iterable[V], key: Callable[[V], K]) -> dict[K, V]:
    """Items by key, the last one winning (an upsert batch that names a key twice)."""
    return {key(item): item for item in items}
