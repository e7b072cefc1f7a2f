"""Workers in this process: the in-process stack of `evolve --local` and of tests.

:class:`LocalWorkers` runs `n` :class:`workers.Worker` loops as threads, each
on its own link of an :class:`services.coordinator.InProcessTransport`; the
episode kernels release the GIL, so the threads evaluate in parallel.
:func:`local_coordinator` is a coordinator on that transport. Only the
composition root wires a worker to a coordinator like this: services and
workers never import each other.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from services.coordinator import Coordinator, InProcessTransport
from services.store import MemoryStore, Store
from workers import Worker

__all__ = ["LocalWorkers", "local_coordinator"]


class LocalWorkers:
    """`n` workers as threads on `transport` (ids ``local-0`` ...); a context manager."""

    def __init__(self, transport: InProcessTransport, n: int, worker: type[Worker] = Worker,
                 **options: Any) -> None:
        self.transport = transport
        self.workers = [worker(transport.link, transport.keys.prefix, worker_id=f"local-{k}",
                               processes=n, where="in-process", **options) for k in range(n)]
        self._threads = [threading.Thread(target=w.run, name=w.worker_id, daemon=True)
                         for w in self.workers]
        for t in self._threads:
            t.start()

    def __enter__(self) -> LocalWorkers:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def stop(self, timeout: float = 30.0) -> None:
        """As on SIGTERM: finish the job in hand, give back the prefetched ones, leave."""
        for w in self.workers:
            w.stopping.set()
            getattr(w.link, "wake", lambda: None)()
        for t in self._threads:
            t.join(timeout)


@contextmanager
def local_coordinator(store: Store | None = None, workers: int = 0,
                      **options: Any) -> Iterator[Coordinator]:
    """A coordinator on an in-process transport (a memory store unless given) with
    `workers` local workers; closed, workers first, at the end."""
    transport = InProcessTransport()
    coordinator = Coordinator(store or MemoryStore(), transport, **options)
    pool = LocalWorkers(transport, workers) if workers else None
    try:
        yield coordinator
    finally:
        if pool is not None:
            pool.stop()
        coordinator.close()
