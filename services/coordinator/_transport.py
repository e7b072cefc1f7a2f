"""The coordinator's transport interface, and the gate every transport feeds.

A :class:`Transport` carries workers' messages to the coordinator and its
answers back; it knows nothing of jobs. What arrives goes through one
:class:`Gate` whatever the transport: the bytes are decoded and validated
first (a bad message is counted, answered with an error and reaches
nothing else), results riding on a poll are applied, the poll is held in the
:class:`Dispatcher` until a job or its hold's end, and a presence coming up
or going down (a liveliness token, an in-process link) tells the dispatcher
which workers may be handed jobs. Two transports exist: Zenoh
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
                 on_left: Callable[[str], None] | None = None) -> None:
        self.dispatcher = dispatcher
        self.hold_s = hold_s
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
        self.dispatcher.worker_joined(worker_id)
        self._on_joined(worker_id)

    def left(self, worker_id: str) -> None:
        """A worker's presence went: its jobs are queued again."""
        lost = self.dispatcher.worker_left(worker_id)
        log.info("worker %s left; %d job(s) re-queued", worker_id, lost)
        self._on_left(worker_id)

    def counts(self) -> dict[str, object]:
        """{"bad_messages": n, "results_by_path": {"poll": n, "result_key": n}}."""
        with self._lock:
            return {"bad_messages": self.bad_messages,
                    "results_by_path": dict(self.results_by_path)}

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
