"""The in-process transport: workers as threads of the coordinator's own process.

Each worker gets a :class:`InProcessLink` (``transport.link(worker_id)``), the
`common.wire.Link` a Zenoh session would be: its presence is up from the
link's creation to its close, its polls and results are the same bytes a
Zenoh query would carry, and they go through the same :class:`Gate` (decode,
validation, tickets, content checks). Only the network is left out. Used by
`plumeforge evolve --local` and by tests that exercise the coordinator or the
API rather than Zenoh (tests/services/test_transport_contract.py runs the
rules over both transports).
"""

from __future__ import annotations

import queue
import threading

from common.wire import Keys, Reply
from services.coordinator._transport import Gate, Transport

__all__ = ["InProcessLink", "InProcessTransport"]


class InProcessTransport(Transport):
    """Direct calls into the gate; links for in-process workers."""

    def __init__(self, keys: Keys | None = None) -> None:
        self.keys = keys or Keys()
        self._gate: Gate | None = None
        self._links: set[InProcessLink] = set()
        self._lock = threading.Lock()

    def describe(self) -> str:
        return "in-process"

    def open(self, gate: Gate) -> None:
        self._gate = gate

    def close(self) -> None:
        with self._lock:
            links = list(self._links)
        for link in links:
            link.close()
        self._gate = None

    def gate(self) -> Gate:
        if self._gate is None:
            raise ConnectionError("the in-process transport is not open")
        return self._gate

    def link(self, worker_id: str) -> InProcessLink:
        """A worker's link; its presence comes up now (a liveliness token would)."""
        link = InProcessLink(self, worker_id)
        with self._lock:
            self._links.add(link)
        self.gate().joined(worker_id)
        return link

    def _closed(self, link: InProcessLink) -> None:
        with self._lock:
            self._links.discard(link)
        if self._gate is not None:
            self._gate.left(link.worker_id, certain=True)  # closed: never merely busy


class InProcessLink:
    """One in-process worker's link (`common.wire.Link`)."""

    def __init__(self, transport: InProcessTransport, worker_id: str) -> None:
        self.transport = transport
        self.worker_id = worker_id
        self._closed = threading.Event()
        self._waits: set[queue.Queue[Reply]] = set()
        self._lock = threading.Lock()

    def query(self, key: str, payload: bytes, timeout: float) -> list[Reply]:
        if self._closed.is_set():
            raise ConnectionError(f"link of {self.worker_id} is closed")
        gate, keys = self.transport.gate(), self.transport.keys
        if key == keys.result:
            return [gate.result(payload)]
        if key != keys.next_job:
            return []  # nobody answers other keys (as with no queryable on them)
        box: queue.Queue[Reply] = queue.Queue(2)  # answered by whichever thread matches
        with self._lock:
            self._waits.add(box)
        try:
            gate.poll(payload, lambda data: box.put_nowait(Reply(ok=data)),
                      lambda text: box.put_nowait(Reply(err=text)))
            return [box.get(timeout=timeout)]
        except queue.Empty:  # the answer, if it comes, goes nowhere (as a timed-out query's)
            return []
        finally:
            with self._lock:
                self._waits.discard(box)

    def wake(self) -> None:
        """End the polls waiting now with an empty answer (their worker is stopping; what
        rode on them was taken); a job handed to one after that is queued again when the
        link closes."""
        with self._lock:
            for box in self._waits:
                box.put_nowait(Reply(ok=b""))

    def close(self) -> None:
        if not self._closed.is_set():
            self._closed.set()
            self.transport._closed(self)
