"""The coordinator's transport interface, and the gate every transport feeds.

A :class:`Transport` carries workers' messages to the coordinator and its
answers back; it knows nothing of jobs. What arrives goes through one
:class:`Gate` whatever the transport: the bytes are decoded and validated
first (a bad message is counted, answered with an error and reaches
nothing else), results riding on a poll are applied, the poll is held in the
:class:`Dispatcher` until a job or its hold's end, and a presence coming up
or going down (a liveliness token, an in-process link) tells the dispatcher
which workers may be handed jobs.

A presence that goes without the certainty that its worker is gone (a liveliness token
whose link lease ran out: the worker may be dead, or alive on a machine too busy to
answer in time) starts a grace period instead (``grace_s``): the worker is handed no new
job, but keeps the jobs it holds; if its token comes back within the grace, it carries on
as if nothing happened (no "left", nothing re-queued, its results accepted); if not, it
has left. A worker known to be dead (a process of this machine that no longer runs,
``gone``) or an in-process link leaves at once. Two transports exist: Zenoh
(:class:`ZenohTransport`, between processes and machines) and in-process
(:class:`InProcessTransport`, workers as threads of this process, for
`evolve --local` and tests). tests/services/test_transport_contract.py runs
the same rules over both.
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable

from common.wire import Hello, Reply, ResultMessage, WireError, decode
from services.coordinator._dispatcher import Dispatcher, PendingQuery

__all__ = ["Gate", "Transport"]

log = logging.getLogger("plumeforge.transport")


class Gate:
    """Decode, validate and apply what workers send; count what is refused."""

    def __init__(self, dispatcher: Dispatcher, hold_s: float = 5.0,
                 on_hello: Callable[[Hello], None] | None = None,
                 on_joined: Callable[[str], None] | None = None,
                 on_left: Callable[[str], None] | None = None, grace_s: float = 0.0,
                 gone: Callable[[str], bool] | None = None) -> None:
        self.dispatcher = dispatcher
        self.hold_s = hold_s
        self.grace_s = grace_s
        self._gone = gone or (lambda w: False)
        self._away: dict[str, float] = {}  # worker id -> monotonic end of its grace
        self.back_within_grace = 0  # presences lost and back before their grace ended
        self._on_hello = on_hello or (lambda h: None)
        self._on_joined = on_joined or (lambda w: None)
        self._on_left = on_left or (lambda w: None)
        self._lock = threading.Lock()  # transports call in from several threads
        self.bad_messages = 0
        self.results_by_path = collections.Counter[str]()  # accepted: "poll", "result_key"

    def poll(self, data: bytes | None, answer: Callable[[bytes], None],
             refuse: Callable[[str], None]) -> None:
        """A worker's long-poll: `answer(job bytes or b"")` is called once, now or when a
        job is free or the hold ends; `refuse(text)` instead when the poll is bad."""
        try:
            hello = decode(Hello, data)
        except WireError as err:
            self._bad(err)
            refuse(f"rejected: {err}")
            return
        for result in hello.results:  # finished jobs handed back with the poll
            ack = self.dispatcher.result(result)
            if ack != "ok":  # no poll is held for it: the worker resends on the result key
                self._refused(ack)
                refuse(f"result for {result.job_id}: {ack}")
                return
            self._count("poll")
        self._on_hello(hello)
        self.dispatcher.poll(PendingQuery(hello.worker_id, answer, time.time() + self.hold_s))

    def result(self, data: bytes | None) -> Reply:
        """A result on the result key: ``ok`` "ok" or "ignored: why", ``err`` when refused."""
        try:
            message = decode(ResultMessage, data)
        except WireError as err:
            self._bad(err)
            return Reply(err=f"rejected: {err}")
        ack = self.dispatcher.result(message)
        if ack == "ok":
            self._count("result_key")
        elif self._refused(ack):
            return Reply(err=ack)
        return Reply(ok=ack.encode())

    def joined(self, worker_id: str) -> None:
        """A worker's presence came up: its polls may be handed jobs."""
        with self._lock:
            back = self._away.pop(worker_id, None) is not None
        self.dispatcher.worker_joined(worker_id)
        if back:
            log.info("worker %s is back within its grace", worker_id)
            with self._lock:
                self.back_within_grace += 1
        else:
            self._on_joined(worker_id)

    def left(self, worker_id: str, certain: bool = False) -> None:
        """A worker's presence went. `certain`: it is gone (its link was closed), so its
        jobs are queued again now; else it may only be busy: it gets a grace period."""
        if certain or self.grace_s <= 0 or self._gone(worker_id):
            self._leave(worker_id)
            return
        self.dispatcher.worker_away(worker_id)
        with self._lock:
            self._away[worker_id] = time.monotonic() + self.grace_s
        log.info("worker %s unreachable: it keeps its jobs for %.0f s", worker_id, self.grace_s)

    def expire(self) -> None:
        """End the grace of workers away for longer than it, or known dead meanwhile (a
        worker that exits cleanly takes its token down a moment before its process ends);
        the coordinator's reaper calls this every 0.1 s."""
        now = time.monotonic()
        with self._lock:
            away = list(self._away.items())
        due = [w for w, end in away if end <= now or self._gone(w)]
        with self._lock:
            for w in due:
                self._away.pop(w, None)
        for w in due:
            self._leave(w)

    def _leave(self, worker_id: str) -> None:
        with self._lock:
            self._away.pop(worker_id, None)
        lost = self.dispatcher.worker_left(worker_id)
        log.info("worker %s left; %d job(s) re-queued", worker_id, lost)
        self._on_left(worker_id)

    def away(self) -> list[str]:
        """Workers in their grace period now."""
        with self._lock:
            return sorted(self._away)

    def counts(self) -> dict[str, object]:
        """{"bad_messages": n, "results_by_path": {"poll": n, "result_key": n},
        "away": [worker ids in their grace now], "back_within_grace": n}."""
        with self._lock:
            return {"bad_messages": self.bad_messages,
                    "results_by_path": dict(self.results_by_path), "away": sorted(self._away),
                    "back_within_grace": self.back_within_grace}

    def _count(self, path: str) -> None:
        with self._lock:
            self.results_by_path[path] += 1

    def _refused(self, ack: str) -> bool:
        """Count a result refused for its content (a bad message); True if it was."""
        if not ack.startswith("rejected"):
            return False
        with self._lock:
            self.bad_messages += 1
        return True

    def _bad(self, err: Exception) -> None:
        with self._lock:
            self.bad_messages += 1
        log.warning("dropped a malformed message: %s", err)


class Transport(ABC):
    """Carries workers' messages into a :class:`Gate` and its answers back."""

    @abstractmethod
    def open(self, gate: Gate) -> None:
        """Start serving: from now on workers' messages reach `gate`."""

    @abstractmethod
    def close(self) -> None:
        """Stop serving and release what was opened."""

    @abstractmethod
    def describe(self) -> str:
        """Where workers reach it, for logs (an endpoint, "in-process")."""
