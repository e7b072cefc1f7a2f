"""What the API asks of a coordinator, and a coordinator in another process that answers it.

:class:`CoordinatorApi` is the face the REST API and the campaigns use. The
:class:`Coordinator` has it, and so has :class:`RemoteCoordinator`: the coordinator of
`plumeforge up`'s main process, seen from the API's own process. It reads the store
itself (SQLite in WAL mode and PostgreSQL take readers in other processes) and sends
over the :mod:`RPC channel <services.coordinator._rpc>` only what the coordinator
alone can do or knows: submitting and controlling runs, its workers' live state and
its events.
"""

from __future__ import annotations

import contextlib
import functools
import queue
import threading
import time
from typing import Any, Protocol, cast

from common.config import ExperimentConfig
from services.coordinator._coordinator import run_of
from services.coordinator._rpc import STATUS, RpcClient
from services.store import RunRecord, Store

__all__ = ["COORDINATOR_CALLS", "STATUS_BEFORE", "STORE_WRITES", "CoordinatorApi",
           "RemoteCoordinator", "remote_store"]

# what a RemoteCoordinator may call in the coordinator's process
COORDINATOR_CALLS = frozenset({"submit", "pause", "resume", "cancel", "busy", "status",
                               "publish"})
# the store's writes: remote_store sends them to the coordinator's store, so one process
# writes (SQLite: no write transaction of another process to lock against)
STORE_WRITES = frozenset({"create_run", "set_run_status", "set_run_tags", "delete_run",
                          "commit_generation", "rewind_run", "add_trajectories", "add_validation",
                          "put_requested_validation", "create_campaign", "set_campaign_status",
                          "add_campaign_run", "delete_campaign", "upsert_jobs",
                          "drop_unfinished_jobs", "upsert_worker", "close_open_workers"})
# events before which the server pushes a fresh status (they change what it holds)
STATUS_BEFORE = frozenset({"worker_joined", "worker_left", "worker_quarantined"})

EventQueue = queue.Queue[tuple[str, dict[str, Any]]]


class CoordinatorApi(Protocol):
    """Runs, workers and events of a coordinator, as the API and the campaigns use them."""

    store: Store

    def submit(self, exp: ExperimentConfig, name: str | None = None) -> str: ...
    def run(self, run_id: str) -> RunRecord: ...
    def pause(self, run_id: str) -> None: ...
    def resume(self, run_id: str) -> None: ...
    def cancel(self, run_id: str) -> None: ...
    def wait(self, run_id: str, timeout: float | None = None) -> RunRecord: ...
    def busy(self) -> bool: ...
    def worker_processes(self) -> int: ...
    def snapshot(self) -> dict[str, Any]: ...
    def publish(self, kind: str, data: dict[str, Any]) -> None: ...
    def subscribe(self, maxsize: int = 1000) -> EventQueue: ...
    def unsubscribe(self, q: EventQueue) -> None: ...


class _RemoteStore:
    """`local` for reading; its writes (STORE_WRITES) done by the coordinator's store."""

    def __init__(self, local: Store, rpc: RpcClient) -> None:
        self._local, self._rpc = local, rpc

    def __getattr__(self, name: str) -> Any:
        if name in STORE_WRITES:
            return functools.partial(self._rpc.call, "store", name)
        return getattr(self._local, name)


def remote_store(local: Store, rpc: RpcClient) -> Store:
    """A store that reads `local` (opened on the coordinator's database in this process)
    and writes through the coordinator's process: one writer, whatever reads."""
    return cast(Store, _RemoteStore(local, rpc))


class RemoteCoordinator:
    """The coordinator of another process: reads from `store` (writes of the API go to
    the coordinator's store: see :func:`remote_store`), the rest over `rpc`.

    Events of `kinds` come over one connection, read by a thread, and are handed to
    every local subscriber (as :meth:`Coordinator.subscribe` does in-process).
    """

    def __init__(self, rpc: RpcClient, store: Store, kinds: tuple[str, ...]) -> None:
        self.rpc = rpc
        self.store = remote_store(store, rpc)
        self._subscribers: list[EventQueue] = []
        self._lock = threading.Lock()
        self._status: dict[str, Any] | None = None  # the latest pushed: see coordinator_status
        self.feed = threading.Thread(target=self._feed, args=(kinds,), name="rpc-events",
                                     daemon=True)
        self.feed.start()

    def _feed(self, kinds: tuple[str, ...]) -> None:
        for event in self.rpc.events(kinds):
            if event[0] == STATUS:
                self._status = event[1]
                continue
            with self._lock:
                subscribers = list(self._subscribers)
            for q in subscribers:
                with contextlib.suppress(queue.Full):
                    q.put_nowait(event)

    def _call(self, method: str, *args: Any) -> Any:
        return self.rpc.call("coordinator", method, *args)

    def submit(self, exp: ExperimentConfig, name: str | None = None) -> str:
        return str(self._call("submit", exp, name))

    def run(self, run_id: str) -> RunRecord:
        return run_of(self.store, run_id)

    def pause(self, run_id: str) -> None:
        self._call("pause", run_id)

    def resume(self, run_id: str) -> None:
        self._call("resume", run_id)

    def cancel(self, run_id: str) -> None:
        self._call("cancel", run_id)

    def wait(self, run_id: str, timeout: float | None = None) -> RunRecord:
        """Until the run is over (or `timeout`): the store, read every 0.2 s."""
        end = None if timeout is None else time.monotonic() + timeout
        run = self.run(run_id)
        while run.status in ("queued", "running") and (end is None
                                                        or time.monotonic() < end):
            time.sleep(0.2)
            run = self.run(run_id)
        return run

    def busy(self) -> bool:
        return bool(self._call("busy"))

    def _pushed(self) -> dict[str, Any]:
        """The coordinator's status as last pushed (at most 0.25 s old, and newer than any
        worker event handed to a subscriber); asked for before the first push."""
        status = self._status
        if status is None:
            status = self._call("status")
        return status

    def worker_processes(self) -> int:
        return int(self._pushed()["worker_processes"])

    def snapshot(self) -> dict[str, Any]:
        snap: dict[str, Any] = self._pushed()["snapshot"]
        return snap

    def publish(self, kind: str, data: dict[str, Any]) -> None:
        self._call("publish", kind, data)

    def subscribe(self, maxsize: int = 1000) -> EventQueue:
        q: EventQueue = queue.Queue(maxsize)
        with self._lock:
            self._subscribers.append(q)
        return q

    def unsubscribe(self, q: EventQueue) -> None:
        with self._lock:
            if q in self._subscribers:
                self._subscribers.remove(q)
