"""Server-Sent Events: the coordinator's thread-side events bridged to asyncio subscribers.

One bridge thread reads one coordinator subscription (a ``queue.Queue``) and
hands each event to every connected client's ``asyncio.Queue`` through
``loop.call_soon_threadsafe``, so the event loop never blocks on a thread
queue. An event reaches a client within milliseconds of its emission (the
coordinator emits a generation right after its commit).

Wire format (text/event-stream), one event::

    id: 17
    event: generation
    data: {"run_id": "…", "generation": 2, "best_fitness": 0.41, …, "emitted_at": 1.7e9}

Kinds: run_status, generation, worker_joined, worker_left, worker_quarantined (a worker
caught handing in a wrong result), campaign_trial, campaign_status. A comment line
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
from services.coordinator import Coordinator

__all__ = ["STREAMED_KINDS", "EventHub", "format_sse"]

STREAMED_KINDS = ("run_status", "generation", "worker_joined", "worker_left",
                  "worker_quarantined", "campaign_trial", "campaign_status")
Event = tuple[str | None, str]  # the run it is of (None: any), its SSE text


def format_sse(event_id: int, kind: str, data: dict[str, Any]) -> str:
    return f"id: {event_id}\nevent: {kind}\ndata: {json.dumps(data, default=str)}\n\n"


class EventHub:
    """Fans the coordinator's events out to asyncio queues, one per connected client."""

    def __init__(self, coordinator: Coordinator) -> None:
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
        self._broadcast(None)  # ends every open stream

    def _pump(self) -> None:
        assert self._source is not None
        while not self._stop.is_set():
            try:
                kind, data = self._source.get(timeout=0.25)
            except queue.Empty:
                continue
            if kind in STREAMED_KINDS:  # formatted once, whatever the number of clients
                body = clean({**data, "emitted_at": time.time()})
                self._broadcast((body.get("run_id"), format_sse(next(self._ids), kind, body)))

    def _broadcast(self, event: Event | None) -> None:
        """Hand `event` to every client: one wake-up per event loop (uvicorn has one),
        not one per client."""
        with self._lock:
            clients = list(self._clients)
        by_loop: dict[asyncio.AbstractEventLoop, list[asyncio.Queue[Event | None]]] = {}
        for loop, q in clients:
            by_loop.setdefault(loop, []).append(q)
        for loop, queues in by_loop.items():
            with contextlib.suppress(RuntimeError):  # that loop has closed
                loop.call_soon_threadsafe(_offer_all, queues, event)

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
                if event is None:
                    return
                of_run, text = event
                if run_id is None or of_run in (None, run_id):
                    yield text
        finally:
            with self._lock:
                self._clients.discard(client)


def _offer_all(queues: list[asyncio.Queue[Event | None]], event: Event | None) -> None:
    for q in queues:
        _offer(q, event)


def _offer(q: asyncio.Queue[Event | None], event: Event | None) -> None:
    with contextlib.suppress(asyncio.QueueFull):  # a client that stopped reading loses events
        q.put_nowait(event)
