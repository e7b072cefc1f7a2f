"""One generation's results as they come in from the transport's threads: what the
verifier wants checked waits until it matched, every result remembers its worker, and a
worker caught lying loses all of its results of the generation (services/coordinator/
_runloop.py drives it; docs/service.md, "Verified results")."""

from __future__ import annotations

import math
import threading
from collections.abc import Callable

from common.wire import ItemResult, JobItem, ResultMessage
from services.coordinator._dispatcher import Job
from services.coordinator._verify import Verifier

__all__ = ["Collector", "JobFailedError"]


class JobFailedError(RuntimeError):
    """A job of the generation failed every attempt: the run cannot go on."""


class Collector:
    """Results of one generation, filled from the transport's threads.

    With a :class:`Verifier`, a result it wants checked waits in ``checking`` and counts
    only once it matched; every result remembers its worker, so that a worker caught
    lying loses all of its results of the generation (:meth:`drop_worker`)."""

    def __init__(self, n: int, verifier: Verifier | None = None,
                 best_before: float = math.inf) -> None:
        self.n = n
        self.results: dict[int, ItemResult] = {}
        self.workers: dict[int, str] = {}  # index -> the worker whose result it is
        self.checking: dict[int, tuple[ItemResult, str]] = {}  # awaiting the verifier
        self.verified: set[int] = set()  # indices whose result the verifier checked
        self.dropped: set[str] = set()  # workers whose results no longer count
        self.failure = ""  # why a job failed for good
        self.cond = threading.Condition()
        self.verifier = verifier
        self.best_before = best_before  # the run's best before this generation
        self.best = best_before  # ... and with this generation's results so far
        self.closed = False  # complete and handed to tell: nothing changes any more

    def add(self, job: Job, message: ResultMessage) -> None:
        to_check: list[tuple[JobItem, ItemResult]] = []
        payloads = {it.index: it for it in job.message.items}
        m, worker_id = job.message, message.worker_id
        with self.cond:
            if worker_id in self.dropped:  # quarantined while its result was on its way in
                return
            for item in message.results:
                if item.index in self.results or item.index in self.checking:
                    continue
                new_best = item.fitness < self.best
                self.best = min(self.best, item.fitness)
                if self.verifier is not None and self.verifier.wanted(
                        worker_id, m.run_id, m.generation, item.index, new_best):
                    self.checking[item.index] = (item, worker_id)
                    to_check.append((payloads[item.index], item))
                else:
                    self.results[item.index] = item
                    self.workers[item.index] = worker_id
            self.cond.notify_all()
        for payload, item in to_check:
            assert self.verifier is not None
            self.verifier.check(m.experiment, m.generation, payload, item, worker_id,
                                self._checked(item, worker_id))

    def unverified(self) -> set[str]:
        """The workers with a result in this generation that was taken unchecked."""
        with self.cond:
            return {w for i, w in self.workers.items() if i not in self.verified}

    def _checked(self, item: ItemResult, worker_id: str) -> Callable[[bool], None]:
        def done(ok: bool) -> None:
            with self.cond:
                if self.checking.get(item.index) != (item, worker_id):
                    return  # dropped meanwhile (its worker was quarantined)
                del self.checking[item.index]
                if ok:
                    self.results[item.index] = item
                    self.workers[item.index] = worker_id
                    self.verified.add(item.index)
                self.cond.notify_all()
        return done

    def drop_worker(self, worker_id: str) -> list[int]:
        """Forget every result of `worker_id` (in or being checked); their indices. None
        once the generation is complete: it was told already."""
        with self.cond:
            if self.closed:
                return []
            self.dropped.add(worker_id)
            gone = sorted([i for i, w in self.workers.items() if w == worker_id]
                          + [i for i, (_, w) in self.checking.items() if w == worker_id])
            for i in gone:
                self.results.pop(i, None)
                self.workers.pop(i, None)
                self.checking.pop(i, None)
                self.verified.discard(i)
            self.best = min([self.best_before, *(r.fitness for r in self.results.values())])
            self.cond.notify_all()
            return gone

    def fail(self, job: Job, why: str) -> None:
        with self.cond:
            self.failure = self.failure or why
            self.cond.notify_all()

    def wake(self) -> None:
        """Make :meth:`wait` look at its stop event now (the run is stopping)."""
        with self.cond:
            self.cond.notify_all()

    def wait(self, stop: threading.Event) -> bool:
        """Until every index is in (True) or the run stops (False); raises JobFailedError."""
        with self.cond:
            while len(self.results) < self.n and not stop.is_set() and not self.failure:
                self.cond.wait(1.0)  # woken by results, failures and stops
            if self.failure:
                raise JobFailedError(self.failure)
            self.closed = len(self.results) == self.n
            return self.closed
