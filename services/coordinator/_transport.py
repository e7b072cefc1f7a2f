"""The coordinator's side of the Zenoh job transport.

One session, either the embedded router (listening on loopback by default)
or a client of a standalone router. It declares two queryables, `jobs/next`
(workers' long-polls, which may carry the results of their finished jobs)
and `jobs/result`, and a liveliness subscriber on `workers/*` (a token
coming up lets that worker's polls be handed jobs; its going re-queues
them). Every incoming message is decoded and validated first; a bad one,
or a result the dispatcher refuses for its content, is logged, counted and
answered with an error, and reaches nothing else.
"""

from __future__ import annotations

import collections
import contextlib
import logging
import threading
import time
from collections.abc import Callable
from typing import Any

import zenoh

from common.wire import (
    Hello,
    Keys,
    ResultMessage,
    WireError,
    client_config,
    decode,
    router_config,
    session_config,
)
from services.coordinator._dispatcher import Dispatcher, PendingQuery

__all__ = ["CoordinatorTransport"]

log = logging.getLogger("plumeforge.transport")


class CoordinatorTransport:
    """Zenoh session + queryables + liveliness, feeding a :class:`Dispatcher`."""

    def __init__(self, dispatcher: Dispatcher, keys: Keys, listen: str | None,
                 connect: str | None, hold_s: float = 5.0,
                 on_hello: Callable[[Hello], None] | None = None,
                 on_worker_joined: Callable[[str], None] | None = None,
                 on_worker_left: Callable[[str], None] | None = None,
                 config_file: str | None = None) -> None:
        self.dispatcher = dispatcher
        self.keys = keys
        self.hold_s = hold_s
        self._on_hello = on_hello or (lambda h: None)
        self._on_joined = on_worker_joined or (lambda w: None)
        self._on_left = on_worker_left or (lambda w: None)
        config = client_config(connect) if connect else router_config(listen or
                                                                     "tcp/127.0.0.1:7447")
        # the two queryables' callbacks run on different threads: counts under a lock
        self._count_lock = threading.Lock()
        self.bad_messages = 0
        self.results_by_path = collections.Counter[str]()  # accepted results: "poll", "result_key"
        self.session = self._open(config, config_file)
        cb = zenoh.handlers.Callback
        self._next = self.session.declare_queryable(keys.next_job, cb(self._on_next,
                                                                      indirect=False))
        self._result = self.session.declare_queryable(keys.result, cb(self._on_result,
                                                                      indirect=False))
        self._live = self.session.liveliness().declare_subscriber(
            keys.workers, cb(self._on_liveliness, indirect=False), history=True)
        self._stop = threading.Event()
        self._reaper = threading.Thread(target=self._reap, name="reaper", daemon=True)
        self._reaper.start()

    @staticmethod
    def _open(config: str, config_file: str | None) -> zenoh.Session:
        delay = 0.2
        for _ in range(50):
            try:
                return zenoh.open(session_config(config, config_file))
            except zenoh.ZError as err:  # a router not up yet: retry with backoff
                log.warning("zenoh open failed (%s); retrying in %.1f s", err, delay)
                time.sleep(delay)
                delay = min(2 * delay, 4.0)
        raise RuntimeError("could not open a Zenoh session")

    # -- callbacks (zenoh threads) -------------------------------------------------
    def _on_next(self, query: zenoh.Query) -> None:
        try:
            hello = decode(Hello, _payload(query))
        except WireError as err:
            self._bad(query, err)
            return
        for result in hello.results:  # finished jobs handed back with the poll
            ack = self.dispatcher.result(result)
            if ack != "ok":  # no poll is held for it: the worker resends on the result key
                self._refused(ack)
                _reply_err(query, f"result for {result.job_id}: {ack}")
                return
            self._count("poll")
        self._on_hello(hello)

        def answer(data: bytes, q: zenoh.Query = query) -> None:
            try:
                q.reply(self.keys.next_job, data)
                q.drop()
            except Exception as exc:  # the poller went away: nothing to answer
                log.debug("reply to a dropped poll failed: %s", exc)

        self.dispatcher.poll(PendingQuery(hello.worker_id, answer, time.time() + self.hold_s))

    def _on_result(self, query: zenoh.Query) -> None:
        try:
            message = decode(ResultMessage, _payload(query))
        except WireError as err:
            self._bad(query, err)
            return
        ack = self.dispatcher.result(message)
        if ack == "ok":
            self._count("result_key")
        elif self._refused(ack):
            _reply_err(query, ack)
            return
        try:
            query.reply(self.keys.result, ack.encode())
            query.drop()
        except Exception as exc:
            log.debug("ack failed: %s", exc)

    def _on_liveliness(self, sample: zenoh.Sample) -> None:
        worker_id = str(sample.key_expr).rsplit("/", 1)[-1]
        if sample.kind == zenoh.SampleKind.PUT:
            self.dispatcher.worker_joined(worker_id)
            self._on_joined(worker_id)
        elif sample.kind == zenoh.SampleKind.DELETE:
            lost = self.dispatcher.worker_left(worker_id)
            log.info("worker %s left; %d job(s) re-queued", worker_id, lost)
            self._on_left(worker_id)

    def results_counts(self) -> dict[str, int]:
        """Accepted results by the path they came on ("poll", "result_key")."""
        with self._count_lock:
            return dict(self.results_by_path)

    def _count(self, path: str) -> None:
        with self._count_lock:
            self.results_by_path[path] += 1

    def _refused(self, ack: str) -> bool:
        """Count a result refused for its content (a bad message); True if it was."""
        if not ack.startswith("rejected"):
            return False
        with self._count_lock:
            self.bad_messages += 1
        return True

    def _bad(self, query: zenoh.Query, err: Exception) -> None:
        with self._count_lock:
            self.bad_messages += 1
        log.warning("dropped a malformed message on %s: %s", query.key_expr, err)
        _reply_err(query, f"rejected: {err}")

    def _reap(self) -> None:
        while not self._stop.wait(0.1):
            try:
                self.dispatcher.reap()
            except Exception:
                log.exception("reaper failed")

    def live_workers(self) -> list[str]:
        """Worker ids whose liveliness tokens are up."""
        replies = self.session.liveliness().get(self.keys.workers, timeout=2.0)
        return [str(r.ok.key_expr).rsplit("/", 1)[-1] for r in replies if r.ok is not None]

    def close(self) -> None:
        self._stop.set()
        for handle in (self._next, self._result, self._live):
            with contextlib.suppress(Exception):
                handle.undeclare()
        self.session.close()


def _reply_err(query: zenoh.Query, text: str) -> None:
    try:
        query.reply_err(text.encode()[:512])
        query.drop()
    except Exception as exc:  # the sender went away
        log.debug("error reply failed: %s", exc)


def _payload(query: zenoh.Query) -> bytes | None:
    payload: Any = query.payload
    return None if payload is None else payload.to_bytes()
