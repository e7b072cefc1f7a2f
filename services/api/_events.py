"""Server-Sent Events: the coordinator's thread-side events bridged to asyncio subscribers.

One bridge thread reads one coordinator subscription (a ``queue.Queue``) and
hands the events of each 50 ms (``FLUSH_S``) to every connected client's
``asyncio.Queue`` with one ``loop.call_soon_threadsafe``, so the event loop never
blocks on a thread queue, and a client gets what queued up for it in one write. An
event reaches a client within about 50 ms of its emission (the coordinator emits a
generation right after its commit).

Wire format (text/event-stream), one event::

    id: 17
    event: generation
    data: {"run_id": "…", "generation": 2, "best_fitness": 0.41, …, "emitted_at": 1.7e9}

Kinds: run_status, generation, run_rewound (a run taken back to before a generation: its
later generations are gone), store_fault and store_recovered (a run's store call refused
by an operational fault, and done at last), worker_joined, worker_left,
worker_quarantined (a worker caught handing in a wrong result), campaign_trial,
campaign_status. A comment line
``: keep-alive`` is sent every 15 s of silence.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import queue
import threading
import time
from collections.abc import AsyncIterator
from typing import Any

from services.api._schemas import clean
from services.coordinator import CoordinatorApi

__all__ = ["STREAMED_KINDS", "EventHub", "format_sse"]

STREAMED_KINDS = ("run_status", "generation", "run_rewound", "store_fault", "store_recovered",
                  "worker_joined", "worker_left", "worker_quarantined", "campaign_trial",
                  "campaign_status")
Event = tuple[str | None, str]  # the run it is of (None: any), its SSE text
FLUSH_S = 0.05  # events are sent in batches at most this often


def format_sse(event_id: int, kind: str, data: dict[str, Any]) -> str:
    return f"id: {event_id}\nevent: {kind}\ndata: {json.dumps(data, default=str)}\n\n"


class EventHub:
    """Fans the coordinator's events out to asyncio queues, one per connected client."""

    def __init__(self, coordinator: CoordinatorApi) -> None:
        self.coordinator = coordinator
        self._clients: set[tuple[asyncio.AbstractEventLoop, asyncio.Queue[Event | None]]] = set()
        self._lock = threading.Lock()
        self._ids = itertools.count(1)
        self._stop = threading.Event()
        self._source: queue.Queue[tuple[str, dict[str, Any]]] | None = None
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        self._source = self.coordinator.subscribe(maxsize=10_000)
        self._thread = threading.Thread(target=self._pump, name="api-events", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._source is not None:
            self.coordinator.unsubscribe(self._source)
        if self._thread is not None:
            self._thread.join(timeout=2)
        self._broadcast([None])  # ends every open stream

    def _pump(self) -> None:
        assert self._source is not None
        while not self._stop.is_set():
            try:
                events = [self._source.get(timeout=0.25)]
            except queue.Empty:
                continue
            # what comes in the next FLUSH_S goes with it: one wake-up of the event loop and
            # one write per client for all of them (at 100 events a second and 50 clients
            # that is 5,000 writes a second fewer than one per event)
            time.sleep(FLUSH_S)
            while len(events) < 1000:
                try:
                    events.append(self._source.get_nowait())
                except queue.Empty:
                    break
            now = time.time()
            out: list[Event | None] = []
            for kind, data in events:
                if kind in STREAMED_KINDS:  # formatted once, whatever the number of clients
                    body = clean({**data, "emitted_at": now})
                    out.append((body.get("run_id"), format_sse(next(self._ids), kind, body)))
            if out:
                self._broadcast(out)

    def _broadcast(self, events: list[Event | None]) -> None:
        """Hand `events` to every client: one wake-up per event loop (uvicorn has one),
        not one per client or per event."""
        with self._lock:
            clients = list(self._clients)
        by_loop: dict[asyncio.AbstractEventLoop, list[asyncio.Queue[Event | None]]] = {}
        for loop, q in clients:
            by_loop.setdefault(loop, []).append(q)
        for loop, queues in by_loop.items():
            with contextlib.suppress(RuntimeError):  # that loop has closed
                loop.call_soon_threadsafe(_offer_all, queues, events)

    async def stream(self, run_id: str | None = None,
                     keepalive_s: float = 15.0) -> AsyncIterator[str]:
        """The SSE text of every event (of one run, if given) from now until close."""
        client = (asyncio.get_running_loop(), asyncio.Queue[Event | None](maxsize=1000))
        with self._lock:
            self._clients.add(client)
        try:
            yield ": connected\n\n"
            while True:
                try:
                    event = await asyncio.wait_for(client[1].get(), keepalive_s)
                except TimeoutError:
                    yield ": keep-alive\n\n"
                    continue
                # what else is queued goes in the same chunk: under load, one write per
                # client carries many events, not one write per event
                batch = [event]
                while event is not None and not client[1].empty():
                    event = client[1].get_nowait()
                    batch.append(event)
                text = "".join(e[1] for e in batch if e is not None
                               and (run_id is None or e[0] in (None, run_id)))
                if text:
                    yield text
                if event is None:
                    return
        finally:
            with self._lock:
                self._clients.discard(client)


def _offer_all(queues: list[asyncio.Queue[Event | None]], events: list[Event | None]) -> None:
    for q in queues:
        for event in events:
            _offer(q, event)


def _offer(q: asyncio.Queue[Event | None], event: Event | None) -> None:
    with contextlib.suppress(asyncio.QueueFull):  # a client that stopped reading loses events
        q.put_nowait(event)
