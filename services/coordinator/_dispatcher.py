"""The pull queue: jobs wait here until a worker's long-poll takes them.

Thread-safe; the Zenoh callbacks, the run loops and the reaper all call in.
Rules (docs/service.md):
- a job is (job_id, attempt); only the current attempt's result counts, so a
  late, duplicated or forged result is ignored;
- each attempt is handed out with a fresh secret ticket, which only the
  poller's session receives; a result or release counts only with it, so
  no other client can answer for an attempt, whatever worker id it claims;
- jobs go only to pollers whose liveliness token is up; a poll from any
  other id is held until its hold expires and answered empty;
- a result whose content is wrong (indices, a fitness outside the job's
  range) is refused, and the job is queued again at once; one that contradicts
  itself (a fitness that is not what its own metrics give: `Job.outcome_error`)
  is refused too, and its worker quarantined: no honest worker hands one in;
- a job taken by a worker has a lease deadline; past it, or when the
  worker's liveliness token disappears, the job is queued again under a new
  attempt; after `max_attempts` attempts (a release does not count) the job
  fails, and its run with it;
- a worker's long-poll is held until a job is free or its hold expires,
  which is always before the worker's own get() times out;
- pending jobs are handed out round-robin between runs (:class:`FairQueue`), so a
  small run is not starved by a big one whose generation was queued first;
- a quarantined worker (caught handing in a wrong result: services/coordinator/_verify.py)
  gets no job again; its jobs in flight are queued again at once.
"""

from __future__ import annotations

import collections
import hmac
import logging
import math
import secrets
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from common.wire import JobMessage, ResultMessage

__all__ = ["Dispatcher", "FairQueue", "Job", "PendingQuery"]

log = logging.getLogger("plumeforge.dispatcher")


@dataclass
class Job:
    """A job and its bookkeeping."""

    message: JobMessage
    on_done: Callable[[Job, ResultMessage], None]  # called once, with the accepted result
    lease_s: float
    # every fitness of an accepted result lies in [low, high] (the fitness function's range)
    fitness_range: tuple[float, float] = (-math.inf, math.inf)
    on_failed: Callable[[Job, str], None] | None = None  # called once if the job fails
    # why a result's (fitness, metrics) cannot be an evaluation ("" when it can):
    # Method.outcome_error, checked on every result
    outcome_error: Callable[[float, list[dict[str, float]]], str] | None = None
    worker_id: str | None = None
    deadline: float = 0.0
    done: bool = False
    failures: int = 0  # attempts that ended without a result (a release is not one)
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


class FairQueue:
    """Pending jobs, one FIFO per run, served round-robin between runs.

    Each pop takes the next job of the run at the head of the rotation and moves that
    run to the back; a job put back first (lost work, which holds up its generation)
    also brings its run to the head. With one run this is a plain FIFO.
    """

    def __init__(self) -> None:
        self._runs: collections.OrderedDict[str, collections.deque[Job]] = (
            collections.OrderedDict())
        self._size = 0

    def __len__(self) -> int:
        return self._size

    def append(self, job: Job) -> None:
        self._runs.setdefault(job.message.run_id, collections.deque()).append(job)
        self._size += 1

    def appendleft(self, job: Job) -> None:
        run_id = job.message.run_id
        self._runs.setdefault(run_id, collections.deque()).appendleft(job)
        self._runs.move_to_end(run_id, last=False)
        self._size += 1

    def popleft(self) -> Job:
        run_id, jobs = next(iter(self._runs.items()))
        job = jobs.popleft()
        if jobs:
            self._runs.move_to_end(run_id)
        else:
            del self._runs[run_id]
        self._size -= 1
        return job

    def remove(self, job_ids: set[str]) -> None:
        """Forget the pending jobs among `job_ids`."""
        for run_id in list(self._runs):
            kept = collections.deque(j for j in self._runs[run_id] if j.job_id not in job_ids)
            self._size -= len(self._runs[run_id]) - len(kept)
            if kept:
                self._runs[run_id] = kept
            else:
                del self._runs[run_id]


class Dispatcher:
    """Pending jobs, held polls, in-flight jobs with leases and attempts."""

    def __init__(self, on_event: Callable[[str, dict[str, Any]], None] | None = None,
                 max_attempts: int = 5,
                 on_contradiction: Callable[[str, str], None] | None = None) -> None:
        """`on_contradiction(worker_id, why)`: a worker handed in a result that contradicts
        itself (the coordinator quarantines it)."""
        if max_attempts < 1:
            raise ValueError(f"max_attempts must be >= 1, got {max_attempts}")
        self._lock = threading.RLock()
        self._pending = FairQueue()
        self._in_flight: dict[str, Job] = {}
        self._jobs: dict[str, Job] = {}
        self._polls: collections.deque[PendingQuery] = collections.deque()
        self._live: set[str] = set()  # worker ids whose liveliness token is up
        self._quarantined: dict[str, dict[str, Any]] = {}  # worker id -> when and why
        self._failed: list[tuple[Job, str]] = []  # failed jobs, told outside the lock
        self._on_event = on_event or (lambda kind, data: None)
        self.on_contradiction = on_contradiction or (lambda worker_id, why: None)
        self.max_attempts = max_attempts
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
            self._pending.remove(job_ids)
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
        """Hand pending jobs to held polls of live workers, oldest poll first."""
        now = time.time()
        if not self._pending:
            return
        waiting: collections.deque[PendingQuery] = collections.deque()
        while self._pending and self._polls:
            query = self._polls.popleft()
            if query.expires_at <= now:
                query.answer(b"")
            elif query.worker_id not in self._live or query.worker_id in self._quarantined:
                waiting.append(query)  # no token (yet), or no longer trusted: hand nothing
            else:
                self._hand_out(self._pending.popleft(), query, now)
        waiting.extend(self._polls)
        self._polls = waiting

    def _hand_out(self, job: Job, query: PendingQuery, now: float) -> None:
        job.worker_id = query.worker_id
        job.deadline = now + job.lease_s
        job.message = job.message.model_copy(update={"ticket": secrets.token_hex(16)})
        self._in_flight[job.job_id] = job
        job.attempts_history.append((job.attempt, query.worker_id, "taken"))
        query.answer(job.message.model_dump_json().encode())
        self._on_event("job_taken", {"job_id": job.job_id, "attempt": job.attempt,
                                     "worker_id": query.worker_id})

    def worker_joined(self, worker_id: str) -> None:
        """A liveliness token came up: that worker's polls may be handed jobs."""
        with self._lock:
            self._live.add(worker_id)
            self._match()

    def is_live(self, worker_id: str) -> bool:
        with self._lock:
            return worker_id in self._live

    def worker_away(self, worker_id: str) -> None:
        """A worker unreachable for now (maybe only busy): hand it nothing and answer its
        held polls empty (a reply would be lost), but leave it the jobs it holds."""
        with self._lock:
            self._live.discard(worker_id)
            for q in [q for q in self._polls if q.worker_id == worker_id]:
                q.answer(b"")
            self._polls = collections.deque(q for q in self._polls if q.worker_id != worker_id)

    def worker_left(self, worker_id: str) -> int:
        """Re-queue every job in flight on a worker that vanished; returns how many."""
        with self._lock:
            self._live.discard(worker_id)
            lost = [j for j in self._in_flight.values() if j.worker_id == worker_id]
            for job in lost:
                self._requeue(job, "worker left")
            for q in self._polls:
                if q.worker_id == worker_id:
                    q.answer(b"")
            self._polls = collections.deque(q for q in self._polls if q.worker_id != worker_id)
            self._match()
        self._tell_failures()
        return len(lost)

    def quarantine(self, worker_id: str, why: str) -> bool:
        """Hand `worker_id` no job again and queue its jobs in flight again (not counted
        as failed attempts: the job is not at fault). False if it was already."""
        with self._lock:
            if worker_id in self._quarantined:
                return False
            self._quarantined[worker_id] = {"at": time.time(), "why": why}
            for job in [j for j in self._in_flight.values() if j.worker_id == worker_id]:
                self._requeue(job, "worker quarantined", counts=False)
            self._match()
        self._tell_failures()
        return True

    def quarantined(self) -> dict[str, dict[str, Any]]:
        with self._lock:
            return {k: dict(v) for k, v in self._quarantined.items()}

    def _requeue(self, job: Job, why: str, counts: bool = True) -> None:
        """Queue the job again as its next attempt, or fail it after `max_attempts`."""
        self._in_flight.pop(job.job_id, None)
        job.attempts_history.append((job.attempt, job.worker_id, why))
        job.failures += counts
        if job.failures >= self.max_attempts:
            job.done = True
            self._jobs.pop(job.job_id, None)
            self._failed.append((job, f"job {job.job_id} failed {job.failures} attempt(s); "
                                      f"the last: {why}"))
            return
        job.message = job.message.model_copy(update={"attempt": job.attempt + 1,
                                                     "ticket": ""})
        job.worker_id = None
        self._pending.appendleft(job)  # lost work goes first: it holds up a generation
        log.info("requeued job %s as attempt %d (%s)", job.job_id, job.attempt, why)
        self._on_event("job_requeued", {"job_id": job.job_id, "attempt": job.attempt,
                                        "why": why})

    def _tell_failures(self) -> None:
        """Call each failed job's `on_failed` (outside the lock: it may stop its run)."""
        with self._lock:
            failed, self._failed = self._failed, []
        for job, why in failed:
            log.error("%s", why)
            self._on_event("job_failed", {"job_id": job.job_id, "why": why})
            if job.on_failed is not None:
                job.on_failed(job, why)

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
        self._tell_failures()

    # -- results --------------------------------------------------------------------
    def result(self, message: ResultMessage) -> str:
        """Apply a decoded result; returns "ok", "ignored: why" (not this attempt's holder:
        nothing changes) or "rejected: why" (the holder's result is wrong: the job is
        queued again; one that contradicts itself also quarantines its worker)."""
        wrong, contradiction = "", False
        try:
            with self._lock:
                job, why = self._holder_check(message)
                if job is None:
                    return self._reject("ignored", why, message)
                if message.released or message.error:
                    self._requeue(job, message.error or "released by worker",
                                  counts=message.error is not None)
                    self._match()
                    return "ok"
                wrong, contradiction = _content_error(job, message)
                if wrong:
                    self._requeue(job, f"refused result: {wrong}")
                    self._match()
                    verdict = self._reject("rejected", wrong, message)
                else:
                    job.done = True
                    self._in_flight.pop(job.job_id, None)
                    self._jobs.pop(job.job_id, None)
        finally:
            self._tell_failures()
        if wrong:  # outside the lock: quarantining takes it again, and the run loops'
            if contradiction:
                self.on_contradiction(message.worker_id, wrong)
            return verdict
        job.on_done(job, message)  # outside the lock: the run loop may submit more jobs
        self._on_event("job_done", {"job_id": job.job_id, "worker_id": message.worker_id,
                                    "evaluations": len(message.results),
                                    "seconds": message.seconds})
        return "ok"

    def _holder_check(self, message: ResultMessage) -> tuple[Job | None, str]:
        """The job if `message` comes from the holder of its current attempt, else why not."""
        job = self._jobs.get(message.job_id)
        if job is None or job.done:
            return None, "unknown or finished job"
        if message.attempt != job.attempt:
            return None, f"stale attempt ({message.attempt}, current {job.attempt})"
        if self._in_flight.get(job.job_id) is not job:
            return None, f"attempt {job.attempt} is not handed out (queued again)"
        if not hmac.compare_digest(message.ticket, job.message.ticket):
            return None, "wrong ticket (not the session this attempt was handed to)"
        if message.worker_id != job.worker_id:
            return None, f"wrong worker (job taken by {job.worker_id})"
        return job, ""

    def _reject(self, verdict: str, why: str, message: ResultMessage) -> str:
        self.rejected[why.split(" (")[0]] += 1
        log.warning("%s result for %s attempt %d from %s: %s", verdict, message.job_id,
                    message.attempt, message.worker_id, why)
        return f"{verdict}: {why}"

    # -- introspection ----------------------------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        """Counts for the API / dashboard."""
        with self._lock:
            per_worker = collections.Counter(j.worker_id for j in self._in_flight.values())
            return {"pending": len(self._pending), "in_flight": len(self._in_flight),
                    "held_polls": len(self._polls), "in_flight_by_worker": dict(per_worker),
                    "rejected": dict(self.rejected),
                    "quarantined": {k: dict(v) for k, v in self._quarantined.items()}}


def _content_error(job: Job, message: ResultMessage) -> tuple[str, bool]:
    """Why the holder's result cannot be accepted ("" when it can), and whether it
    contradicts itself (a fitness its own metrics do not give: proof of a lie or a bug)."""
    expected = {item.index for item in job.message.items}
    got = [r.index for r in message.results]
    if sorted(got) != sorted(expected) or len(set(got)) != len(got):
        return "results do not match the job", False
    low, high = job.fitness_range
    bad = [r for r in message.results if not (math.isfinite(r.fitness)
                                              and low <= r.fitness <= high)]
    if bad:
        return (f"fitness {bad[0].fitness!r} of individual {bad[0].index} is outside "
                f"[{low}, {high}]"), False
    for r in message.results:
        if not all(math.isfinite(v) for row in r.metrics for v in row.values()):
            return f"a metric of individual {r.index} is not finite", False
    if job.outcome_error is not None:
        for r in message.results:
            why = job.outcome_error(r.fitness, r.metrics)
            if why:
                return (f"individual {r.index} of generation {job.message.generation}: "
                        f"{why}"), True
    return "", False
