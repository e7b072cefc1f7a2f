"""The pull queue: jobs wait here until a worker's long-poll takes them.

Thread-safe; the Zenoh callbacks, the run loops and the reaper all call in.
Rules (docs/service.md):
- a job is (job_id, attempt); only the current attempt's result counts, so a
  late, duplicated or forged result is ignored;
- a job taken by a worker has a lease deadline; past it, or when the
  worker's liveliness token disappears, the job is queued again under a new
  attempt;
- a worker's long-poll is held until a job is free or its hold expires,
  which is always before the worker's own get() times out.
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from common.wire import ItemResult, JobMessage, ResultMessage

__all__ = ["Dispatcher", "Job", "PendingQuery"]

log = logging.getLogger("plumeforge.dispatcher")


@dataclass
class Job:
    """A job and its bookkeeping."""

    message: JobMessage
    on_done: Callable[[Job, ResultMessage], None]  # called once, with the accepted result
    lease_s: float
    worker_id: str | None = None
    deadline: float = 0.0
    done: bool = False
    attempts_history: list[tuple[int, str | None, str]] = field(default_factory=list)

    @property
    def job_id(self) -> str:
        return self.message.job_id

    @property
    def attempt(self) -> int:
        return self.message.attempt


class PendingQuery:
    """A held long-poll: `answer(bytes)` replies once; `expires_at` bounds the hold."""

    def __init__(self, worker_id: str, answer: Callable[[bytes], None], expires_at: float
                 ) -> None:
        self.worker_id = worker_id
        self.answer = answer
        self.expires_at = expires_at


class Dispatcher:
    """Pending jobs, held polls, in-flight jobs with leases and attempts."""

    def __init__(self, on_event: Callable[[str, dict[str, Any]], None] | None = None) -> None:
        self._lock = threading.RLock()
        self._pending: collections.deque[Job] = collections.deque()
        self._in_flight: dict[str, Job] = {}
        self._jobs: dict[str, Job] = {}
        self._polls: collections.deque[PendingQuery] = collections.deque()
        self._on_event = on_event or (lambda kind, data: None)
        self.rejected = collections.Counter[str]()

    # -- submitting ---------------------------------------------------------------
    def submit(self, jobs: list[Job]) -> None:
        """Queue jobs and hand them to any held polls."""
        with self._lock:
            for job in jobs:
                self._jobs[job.job_id] = job
                self._pending.append(job)
            self._match()

    def cancel(self, job_ids: set[str]) -> None:
        """Forget jobs (a cancelled or paused run); their late results are ignored."""
        with self._lock:
            self._pending = collections.deque(j for j in self._pending if j.job_id not in job_ids)
            for jid in job_ids:
                self._in_flight.pop(jid, None)
                self._jobs.pop(jid, None)

    # -- workers ------------------------------------------------------------------
    def poll(self, query: PendingQuery) -> None:
        """A worker asks for work: answer now if a job is pending, else hold the poll."""
        with self._lock:
            self._polls.append(query)
            self._match()

    def _match(self) -> None:
        now = time.time()
        while self._pending and self._polls:
            query = self._polls.popleft()
            if query.expires_at <= now:
                query.answer(b"")
                continue
            job = self._pending.popleft()
            job.worker_id = query.worker_id
            job.deadline = now + job.lease_s
            self._in_flight[job.job_id] = job
            job.attempts_history.append((job.attempt, query.worker_id, "taken"))
            query.answer(job.message.model_dump_json().encode())
            self._on_event("job_taken", {"job_id": job.job_id, "attempt": job.attempt,
                                         "worker_id": query.worker_id})

    def worker_left(self, worker_id: str) -> int:
        """Re-queue every job in flight on a worker that vanished; returns how many."""
        with self._lock:
            lost = [j for j in self._in_flight.values() if j.worker_id == worker_id]
            for job in lost:
                self._requeue(job, "worker left")
            self._polls = collections.deque(q for q in self._polls if q.worker_id != worker_id)
            self._match()
            return len(lost)

    def _requeue(self, job: Job, why: str) -> None:
        self._in_flight.pop(job.job_id, None)
        job.attempts_history.append((job.attempt, job.worker_id, why))
        job.message = job.message.model_copy(update={"attempt": job.attempt + 1})
        job.worker_id = None
        self._pending.appendleft(job)  # lost work goes first: it holds up a generation
        log.info("requeued job %s as attempt %d (%s)", job.job_id, job.attempt, why)
        self._on_event("job_requeued", {"job_id": job.job_id, "attempt": job.attempt,
                                        "why": why})

    def reap(self) -> None:
        """Expire held polls that are due and re-queue jobs whose lease ran out."""
        now = time.time()
        with self._lock:
            keep: collections.deque[PendingQuery] = collections.deque()
            for q in self._polls:
                if q.expires_at <= now:
                    q.answer(b"")
                else:
                    keep.append(q)
            self._polls = keep
            for job in [j for j in self._in_flight.values() if j.deadline <= now]:
                self._requeue(job, "lease expired")
            self._match()

    # -- results --------------------------------------------------------------------
    def result(self, message: ResultMessage) -> str:
        """Apply a decoded result; returns "ok" or why it was ignored."""
        with self._lock:
            job = self._jobs.get(message.job_id)
            if job is None or job.done:
                return self._reject("unknown or finished job", "", message)
            if message.attempt != job.attempt or self._in_flight.get(job.job_id) is not job:
                return self._reject("stale attempt", f"{message.attempt}, current {job.attempt}",
                                    message)
            if message.worker_id != job.worker_id:
                return self._reject("wrong worker", f"job taken by {job.worker_id}", message)
            if message.released or message.error:
                self._requeue(job, message.error or "released by worker")
                self._match()
                return "ok"
            expected = {item.index for item in job.message.items}
            got = [r.index for r in message.results]
            if sorted(got) != sorted(expected) or len(set(got)) != len(got):
                return self._reject("results do not match the job", "", message)
            job.done = True
            self._in_flight.pop(job.job_id, None)
            self._jobs.pop(job.job_id, None)
        job.on_done(job, message)  # outside the lock: the run loop may submit more jobs
        self._on_event("job_done", {"job_id": job.job_id, "worker_id": message.worker_id,
                                    "evaluations": len(message.results),
                                    "seconds": message.seconds})
        return "ok"

    def _reject(self, category: str, detail: str, message: ResultMessage) -> str:
        self.rejected[category] += 1
        why = f"{category} ({detail})" if detail else category
        log.warning("ignored result for %s attempt %d from %s: %s", message.job_id,
                    message.attempt, message.worker_id, why)
        return f"ignored: {why}"

    # -- introspection ----------------------------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        """Counts for the API / dashboard."""
        with self._lock:
            per_worker = collections.Counter(j.worker_id for j in self._in_flight.values())
            return {"pending": len(self._pending), "in_flight": len(self._in_flight),
                    "held_polls": len(self._polls), "in_flight_by_worker": dict(per_worker),
                    "rejected": dict(self.rejected)}


def results_by_index(message: ResultMessage) -> dict[int, ItemResult]:
    return {r.index: r for r in message.results}
