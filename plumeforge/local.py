"""Workers in this process: the in-process stack of `evolve --local` and of tests.

:class:`LocalWorkers` runs `n` :class:`workers.Worker` loops as threads, each
on its own link of an :class:`services.coordinator.InProcessTransport`; the
episode kernels release the GIL, so the threads evaluate in parallel.
:func:`local_coordinator` is a coordinator on that transport. Only the
composition root wires a worker to a coordinator like this: services and
workers never import each other.
"""

from __future__ import annotations

import multiprocessing
import threading
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any

from common.evolution import evaluate_items
from common.wire import ItemResult, JobMessage
from services.coordinator import Coordinator, InProcessLink, InProcessTransport
from services.store import MemoryStore, Store
from workers import Worker, warm_up

__all__ = ["LocalWorkers", "PoolWorker", "local_coordinator"]


class PoolWorker(Worker):
    """A worker thread whose jobs are evaluated, whole, in a process of `pool`."""

    def __init__(self, *args: Any, pool: ProcessPoolExecutor, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.pool = pool

    def evaluate_items(self, job: JobMessage) -> list[ItemResult]:
        outcomes = self.pool.submit(evaluate_items, job.experiment, job.generation,
                                    [(item.index, item.payload) for item in job.items]).result()
        return [ItemResult(index=item.index, fitness=o.fitness, metrics=o.metrics)
                for item, o in zip(job.items, outcomes, strict=True)]


class LocalWorkers:
    """`n` workers as threads on `transport` (ids ``local-0`` ...), evaluating in a pool of
    `processes` spawned processes when given; a context manager."""

    def __init__(self, transport: InProcessTransport, n: int, worker: type[Worker] = Worker,
                 processes: int = 0, **options: Any) -> None:
        self.transport = transport
        self.pool = None
        if processes:
            self.pool = ProcessPoolExecutor(processes, multiprocessing.get_context("spawn"),
                                            initializer=warm_up)
            worker, options = PoolWorker, {**options, "pool": self.pool}
        self.links: list[InProcessLink] = []
        self.workers = [worker(self._link, transport.keys.prefix, worker_id=f"local-{k}",
                               processes=n, where="in-process", **options) for k in range(n)]
        self._threads = [threading.Thread(target=w.run, name=w.worker_id, daemon=True)
                         for w in self.workers]
        for t in self._threads:
            t.start()

    def _link(self, worker_id: str) -> InProcessLink:
        link = self.transport.link(worker_id)
        self.links.append(link)
        return link

    def __enter__(self) -> LocalWorkers:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def stop(self, timeout: float = 30.0) -> None:
        """As on SIGTERM: finish the job in hand, give back the prefetched ones, leave."""
        for w in self.workers:
            w.stopping.set()
        for link in self.links:  # a poll held for a stopping worker ends now
            link.wake()
        for t in self._threads:
            t.join(timeout)
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)


@contextmanager
def local_coordinator(store: Store | None = None, workers: int = 0, processes: int = 0,
                      **options: Any) -> Iterator[Coordinator]:
    """A coordinator on an in-process transport (a memory store unless given) with
    `workers` local workers (evaluating in `processes` pool processes when given);
    closed, workers first, at the end."""
    transport = InProcessTransport()
    coordinator = Coordinator(store or MemoryStore(), transport, **options)
    pool = LocalWorkers(transport, workers, processes=processes) if workers else None
    try:
        yield coordinator
    finally:
        if pool is not None:
            pool.stop()
        coordinator.close()
