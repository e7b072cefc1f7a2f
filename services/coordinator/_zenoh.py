"""The Zenoh transport: workers on any machine reach the coordinator through a router.

One session, either the embedded router (listening on loopback by default)
or a client of a standalone router. It declares two queryables, `jobs/next`
(workers' long-polls, which may carry the results of their finished jobs)
and `jobs/result`, and a liveliness subscriber on `workers/*` (a token
coming up lets that worker's polls be handed jobs; its going re-queues
them). Everything that arrives goes to the :class:`Gate`.
"""

from __future__ import annotations

import contextlib
import logging
from typing import Any

import zenoh

from common.wire import Keys, client_config, open_session, router_config
from services.coordinator._transport import Gate, Transport

__all__ = ["ZenohTransport"]

log = logging.getLogger("plumeforge.transport")


class ZenohTransport(Transport):
    """Queryables + liveliness on one Zenoh session (embedded router or a client)."""

    def __init__(self, keys: Keys | None = None, listen: str | None = "tcp/127.0.0.1:7447",
                 connect: str | None = None, config_file: str | None = None) -> None:
        self.keys = keys or Keys()
        self.listen = None if connect else (listen or "tcp/127.0.0.1:7447")
        self.connect = connect
        self.config_file = config_file
        self._handles: list[Any] = []
        self.session: zenoh.Session | None = None

    def describe(self) -> str:
        return self.connect or self.listen or ""

    def open(self, gate: Gate) -> None:
        config = client_config(self.connect) if self.connect else router_config(self.listen or "")
        self.session = session = open_session(config, self.config_file, attempts=50)
        cb = zenoh.handlers.Callback
        keys = self.keys

        def on_next(query: zenoh.Query) -> None:
            def answer(data: bytes) -> None:
                try:
                    query.reply(keys.next_job, data)
                    query.drop()
                except Exception as exc:  # the poller went away: nothing to answer
                    log.debug("reply to a dropped poll failed: %s", exc)

            gate.poll(_payload(query), answer, lambda text: _reply_err(query, text))

        def on_result(query: zenoh.Query) -> None:
            reply = gate.result(_payload(query))
            if reply.err is not None:
                _reply_err(query, reply.err)
                return
            try:
                query.reply(keys.result, reply.ok or b"")
                query.drop()
            except Exception as exc:
                log.debug("ack failed: %s", exc)

        def on_liveliness(sample: zenoh.Sample) -> None:
            worker_id = str(sample.key_expr).rsplit("/", 1)[-1]
            if sample.kind == zenoh.SampleKind.PUT:
                gate.joined(worker_id)
            elif sample.kind == zenoh.SampleKind.DELETE:
                gate.left(worker_id)

        self._handles = [
            session.declare_queryable(keys.next_job, cb(on_next, indirect=False)),
            session.declare_queryable(keys.result, cb(on_result, indirect=False)),
            session.liveliness().declare_subscriber(keys.workers, cb(on_liveliness,
                                                                     indirect=False),
                                                    history=True)]

    def close(self) -> None:
        for handle in self._handles:
            with contextlib.suppress(Exception):
                handle.undeclare()
        if self.session is not None:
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
