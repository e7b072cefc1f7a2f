"""The coordinator: owns runs, the store (its only writer) and the job transport.

The transport is given (composition root: plumeforge/): :class:`ZenohTransport`
for workers on the network, :class:`InProcessTransport` for workers in this
process; both feed the same :class:`Gate` and :class:`Dispatcher`.
"""

from __future__ import annotations

import collections
import contextlib
import gc
import logging
import queue
import socket
import threading
import time
import uuid
from pathlib import Path
from typing import Any

from common.config import ExperimentConfig
from common.wire import Hello
from services.coordinator._dispatcher import Dispatcher
from services.coordinator._runloop import JobSizing, RunLoop
from services.coordinator._transport import Gate, Transport
from services.coordinator._verify import Verifier, VerifyPolicy
from services.store import (
    FINISHED_STATUSES,
    RunRecord,
    RunStatus,
    Store,
    StoreError,
    WorkerRecord,
    transient,
)

__all__ = ["RESUMABLE_STATUSES", "Coordinator", "CoordinatorError"]

log = logging.getLogger("plumeforge.coordinator")

_MAX_HELLOS = 4096
RESUMABLE_STATUSES: tuple[RunStatus, ...] = ("paused", "failed")


class CoordinatorError(ValueError):
    """A request the coordinator refuses (unknown run, wrong state)."""


def run_of(store: Store, run_id: str) -> RunRecord:
    """The run's record; CoordinatorError for an unknown id."""
    try:
        return store.get_run(run_id)
    except StoreError:
        raise CoordinatorError(f"unknown run {run_id!r}") from None


class Coordinator:
    """Runs many runs at once over one dispatcher; resumes unfinished runs on start."""

    def __init__(self, store: Store, transport: Transport, lease_s: float = 120.0,
                 hold_s: float = 5.0, max_attempts: int = 5,
                 verify: VerifyPolicy | None = None, grace_s: float = 10.0) -> None:
        self.store = store
        self.lease_s = lease_s
        self._lock = threading.RLock()
        # a run's state changes (submit, pause, resume, cancel) one at a time: a cancel
        # never falls between a run's creation or resumption and the start of its loop
        self._control = threading.Lock()
        self._save_lock = threading.Lock()  # taken before self._lock, never after
        self._loops: dict[str, RunLoop] = {}
        self._workers: dict[str, dict[str, Any]] = {}
        # the last Hello of each recent poller: a worker is registered once its
        # liveliness token is up too (bounded: any client can poll under fresh ids)
        self._hellos: collections.OrderedDict[str, Hello] = collections.OrderedDict()
        self._subscribers: list[queue.Queue[tuple[str, dict[str, Any]]]] = []
        self.dispatcher = Dispatcher(on_event=self._event, max_attempts=max_attempts,
                                     on_contradiction=self.quarantine)
        self.verifier = Verifier(verify or VerifyPolicy(), on_mismatch=self.quarantine)
        self.sizing = JobSizing(self.worker_processes)
        self.gate = Gate(self.dispatcher, hold_s, on_hello=self._hello, on_joined=self._joined,
                         on_left=self._left, grace_s=grace_s, gone=self._gone)
        self.transport = transport
        self._close_dead_workers()  # before a worker can reach this coordinator
        transport.open(self.gate)
        self._stop = threading.Event()
        self._flusher = threading.Thread(target=self._flush_workers, name="workers",
                                         daemon=True)
        self._flusher.start()
        self._reaper = threading.Thread(target=self._reap, name="reaper", daemon=True)
        self._reaper.start()
        self._evaluations = 0

    # -- lifecycle --------------------------------------------------------------------
    def _close_dead_workers(self) -> None:
        """Close the worker rows a previous coordinator left open (it was killed, or its
        machine went down, before its close wrote their `left_at`): they are not this
        coordinator's workers. A worker still running reaches this one with its next poll
        and registers under its id again (:meth:`_register`): its row is then open, with
        this coordinator's joined_at and counts."""
        closed = self.store.close_open_workers(time.time())
        if closed:
            log.warning("closed %d worker row(s) left open by a coordinator that did not "
                        "stop: %s", len(closed), ", ".join(closed))

    def start(self) -> list[str]:
        """Resume every run left queued or running by a previous coordinator."""
        # Each generation allocates ~10^5 short-lived objects (payloads, messages,
        # rows); with the default thresholds full collections ran ~120 ms every
        # other generation, stealing a core's worth from the workers.
        gc.freeze()
        gc.set_threshold(50_000, 50, 100)
        resumed = []
        for run in self.store.list_runs():
            if run.status in ("queued", "running"):
                self._launch(run.run_id, ExperimentConfig.model_validate(run.experiment))
                resumed.append(run.run_id)
        if resumed:
            log.info("resumed %d run(s): %s", len(resumed), ", ".join(resumed))
        return resumed

    def close(self) -> None:
        with self._lock:
            loops = list(self._loops.values())
        for loop in loops:
            loop.stop("shutdown")  # not a pause: the run stays "running" and resumes later
        for loop in loops:
            loop.join(timeout=10)
        self._stop.set()
        now = time.time()
        with self._lock:  # they may stay up, but this coordinator no longer sees them
            for w in self._workers.values():
                w["left_at"] = w["left_at"] or now
        self._flush_workers_once()
        self.verifier.close()
        self.transport.close()
        self.store.close()

    # -- runs -----------------------------------------------------------------------
    def submit(self, exp: ExperimentConfig, name: str | None = None) -> str:
        """Create a run for `exp` and start it; returns its id."""
        run_id = uuid.uuid4().hex[:12]
        now = time.time()
        with self._control:
            self.store.create_run(RunRecord(run_id, name or exp.name,
                                            exp.model_dump(mode="json"), exp.seed, "queued",
                                            now, now))
            self._launch(run_id, exp)
        return run_id

    def _launch(self, run_id: str, exp: ExperimentConfig) -> None:
        loop = RunLoop(run_id, exp, self.store, self.dispatcher, self.sizing, self.lease_s,
                       on_event=self._event, verifier=self.verifier)
        with self._lock:
            self._loops[run_id] = loop
        loop.start()

    def _loop(self, run_id: str) -> RunLoop | None:
        with self._lock:
            return self._loops.get(run_id)

    def run(self, run_id: str) -> RunRecord:
        return run_of(self.store, run_id)

    def pause(self, run_id: str) -> None:
        """Stop the run now (the generation being evaluated is dropped unless all its results
        are in); resume() continues from the last committed generation, with the same seeds."""
        with self._control:
            status = self.run(run_id).status
            if status not in ("queued", "running"):
                raise CoordinatorError(f"run {run_id} is {status}, not running")
            loop = self._stop_loop(run_id, "paused")
        self._settle(run_id, loop, "paused")

    def resume(self, run_id: str) -> None:
        """Continue a paused or failed run from its last committed generation (a failed
        run's cause may be gone: a poison job's worker fixed, the store repaired)."""
        self._resumable(run_id)
        old = self._loop(run_id)
        if old is not None:  # over, but its thread may still be dropping its job rows
            old.join()
        with self._control:
            run = self._resumable(run_id)  # a concurrent resume may have been first
            self.store.set_run_status(run_id, "queued")
            self._launch(run_id, ExperimentConfig.model_validate(run.experiment))

    def _resumable(self, run_id: str) -> RunRecord:
        run = self.run(run_id)
        if run.status not in RESUMABLE_STATUSES:
            raise CoordinatorError(f"run {run_id} is {run.status}, not paused or failed")
        return run

    def cancel(self, run_id: str) -> None:
        with self._control:
            run = self.run(run_id)
            if run.status in FINISHED_STATUSES:
                raise CoordinatorError(f"run {run_id} is already {run.status}")
            loop = self._stop_loop(run_id, "cancelled")
        self._settle(run_id, loop, "cancelled")

    def _stop_loop(self, run_id: str, status: RunStatus) -> RunLoop | None:
        """Ask the run's live loop to stop, for `status` (it writes it as it ends); with no
        live loop, write `status` now. The loop stopped, if any (under the control lock)."""
        loop = self._loop(run_id)
        if loop is not None and loop.is_alive():
            loop.stop(status)
            return loop
        self._set_status(run_id, status)
        return None

    def _settle(self, run_id: str, loop: RunLoop | None, status: RunStatus) -> None:
        """Wait for the stopped `loop` to end (outside the control lock: it may be finishing
        a commit), then make sure the run is `status` unless it ended otherwise meanwhile
        (finished, failed, or cancelled by a cancel that came while a pause was ending)."""
        if loop is None:
            return
        loop.join()
        with self._control:
            if self._loop(run_id) is not loop:  # resumed meanwhile: a new loop's run
                return
            if self.run(run_id).status not in (*FINISHED_STATUSES, status):
                self._set_status(run_id, status)

    def _set_status(self, run_id: str, status: RunStatus) -> None:
        """A status no run loop writes (the run has none live), published as theirs are."""
        self.store.set_run_status(run_id, status)
        self._event("run_status", {"run_id": run_id, "status": status})

    def wait(self, run_id: str, timeout: float | None = None) -> RunRecord:
        """Block until the run is no longer queued/running (or timeout)."""
        loop = self._loop(run_id)
        if loop is not None:  # joining the thread costs nothing, polling the store does
            loop.join(timeout)
        return self.run(run_id)

    def busy(self) -> bool:
        """Whether any run loop is still going."""
        with self._lock:
            return any(loop.is_alive() for loop in self._loops.values())

    # -- workers ----------------------------------------------------------------------
    def _hello(self, hello: Hello) -> None:
        """A poll: remember who sent it; register it if its liveliness token is up."""
        with self._lock:  # every poll passes here: no database write under this lock
            self._hellos[hello.worker_id] = hello
            self._hellos.move_to_end(hello.worker_id)
            while len(self._hellos) > _MAX_HELLOS:
                self._hellos.popitem(last=False)
            known = self._workers.get(hello.worker_id)
            if known is not None and known["left_at"] is None:
                return  # the common case: a registered worker polling again
        if self.dispatcher.is_live(hello.worker_id):
            self._register(hello.worker_id)

    def _joined(self, worker_id: str) -> None:
        """A liveliness token came up: register its worker if it has polled already."""
        self._register(worker_id)

    def _register(self, worker_id: str) -> None:
        """A worker with a live token and a Hello joins, or rejoins keeping its history."""
        with self._lock:
            hello = self._hellos.get(worker_id)
            known = self._workers.get(worker_id)
            if hello is None or (known is not None and known["left_at"] is None):
                return
            if known is None:
                self._workers[worker_id] = {"host": hello.host, "pid": hello.pid,
                                            "processes": hello.processes,
                                            "joined_at": time.time(), "left_at": None,
                                            "evaluations": 0}
            else:  # back after a freeze or a lost link: same id, same counts
                known["left_at"] = None
        self._save_workers([worker_id])
        self._event("worker_joined", {"worker_id": worker_id, "host": hello.host,
                                      "rejoined": known is not None})

    def _gone(self, worker_id: str) -> bool:
        """Whether a worker whose presence went is known to be dead: a process of this
        machine that no longer runs (a stopped or busy one runs). Of another machine,
        nothing is known."""
        with self._lock:
            hello = self._hellos.get(worker_id)
        if hello is None or hello.host != socket.gethostname() or not hello.pid:
            return False
        try:  # the state after the command's closing parenthesis: Z zombie, X dead
            state = Path(f"/proc/{hello.pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            return True
        return state in ("Z", "X")

    def _left(self, worker_id: str) -> None:
        with self._lock:
            w = self._workers.get(worker_id)
            if w is None:
                return
            w["left_at"] = time.time()
        self._save_workers([worker_id])
        self._event("worker_left", {"worker_id": worker_id})

    def quarantine(self, worker_id: str, why: str) -> None:
        """A worker handed in a wrong result: it gets no job again, and none of its
        unchecked results stays in a run (RunLoop.forget_worker: evaluated again, or the
        run taken back to before them). Those results no longer count as its
        evaluations; its row is written at once, before the event that makes a client
        read it again."""
        if not self.dispatcher.quarantine(worker_id, why):
            return  # caught before: its results were forgotten then
        with self._lock:
            loops = list(self._loops.values())
        again = sum(loop.forget_worker(worker_id) for loop in loops)
        self.count_evaluations(worker_id, -again)
        with self._lock:
            known = worker_id in self._workers
        if known:
            self._save_workers([worker_id])
        log.warning("worker %s quarantined: %s", worker_id, why)
        self._event("worker_quarantined", {"worker_id": worker_id, "why": why,
                                           "evaluated_again": again})

    def _save_workers(self, worker_ids: list[str] | None = None) -> None:
        """Write workers' rows (all by default) as they are now.

        One writer at a time, each taking its snapshot after the previous write, so
        an older snapshot never overwrites a newer one (a `left_at` stays). The rows
        are written outside ``self._lock``, which every poll takes.
        """
        with self._save_lock:
            with self._lock:
                ids = list(self._workers) if worker_ids is None else worker_ids
                records = [self._worker_record(worker_id) for worker_id in ids]
            for record in records:
                try:
                    self.store.upsert_worker(record)
                except Exception as exc:  # a closing or faulty store: the next flush catches up
                    if transient(exc):
                        log.warning("saving worker %s failed: %s", record.worker_id,
                                    str(getattr(exc, "orig", exc)))
                    else:
                        log.exception("saving worker %s failed", record.worker_id)

    def _worker_record(self, worker_id: str) -> WorkerRecord:
        w = self._workers[worker_id]
        alive = (w["left_at"] or time.time()) - w["joined_at"]
        return WorkerRecord(worker_id, w["host"], w["processes"], w["joined_at"], w["left_at"],
                            w["evaluations"], w["evaluations"] / max(alive, 1e-9))

    def _reap(self) -> None:
        """Expire held polls, leases and graces (every 0.1 s), whatever the transport."""
        while not self._stop.wait(0.1):
            try:
                self.dispatcher.reap()
                self.gate.expire()
            except Exception:
                log.exception("reaper failed")

    def _flush_workers(self) -> None:
        while not self._stop.wait(2.0):
            self._flush_workers_once()

    def _flush_workers_once(self) -> None:
        """Save every worker's evaluation count and throughput (every 2 s and at close)."""
        self._save_workers()

    def worker_processes(self) -> int:
        """Live worker processes that are handed jobs (each polls with its own id)."""
        quarantined = self.dispatcher.quarantined()
        with self._lock:
            return sum(1 for k, w in self._workers.items()
                       if w["left_at"] is None and k not in quarantined)

    # -- events (for the API's stream) ----------------------------------------------
    def _event(self, kind: str, data: dict[str, Any]) -> None:
        if kind == "job_done":
            self.count_evaluations(data["worker_id"], data["evaluations"])
        for q in list(self._subscribers):
            with contextlib.suppress(queue.Full):
                q.put_nowait((kind, data))

    def publish(self, kind: str, data: dict[str, Any]) -> None:
        """Send an event to every subscriber (the SSE stream), as the run loops do."""
        self._event(kind, data)

    def subscribe(self, maxsize: int = 1000) -> queue.Queue[tuple[str, dict[str, Any]]]:
        q: queue.Queue[tuple[str, dict[str, Any]]] = queue.Queue(maxsize)
        self._subscribers.append(q)
        return q

    def unsubscribe(self, q: queue.Queue[tuple[str, dict[str, Any]]]) -> None:
        if q in self._subscribers:
            self._subscribers.remove(q)

    def count_evaluations(self, worker_id: str, n: int) -> None:
        with self._lock:
            w = self._workers.get(worker_id)
            if w is not None:
                w["evaluations"] += n

    def status(self) -> dict[str, Any]:
        """What a RemoteCoordinator shows of this one: its snapshot and live processes."""
        return {"snapshot": self.snapshot(), "worker_processes": self.worker_processes()}

    def snapshot(self) -> dict[str, Any]:
        with self._lock:
            workers = {k: dict(v) for k, v in self._workers.items()}
        return {"dispatcher": self.dispatcher.snapshot(), "workers": workers,
                "verified": self.verifier.counts(), **self.gate.counts()}


