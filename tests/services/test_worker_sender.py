"""The worker's sender over real Zenoh sessions: it retries while nobody answers, and
gives a message up as soon as the coordinator refuses it."""

from __future__ import annotations

import threading
import time

import zenoh

from common.wire import Keys, ResultMessage, router_config, session_config
from tests.services.procs import free_port
from workers import Worker, ZenohLink


def _result(job_id: str) -> ResultMessage:
    return ResultMessage(job_id=job_id, attempt=1, worker_id="w-1", ticket="0" * 32,
                         released=True)


def test_a_refused_result_is_not_resent_and_an_accepted_one_ends_its_retries() -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    keys = Keys()
    queries: list[str] = []

    def on_result(query: zenoh.Query) -> None:
        job_id = ResultMessage.model_validate_json(query.payload.to_bytes()).job_id
        queries.append(job_id)
        if job_id.startswith("refused"):
            query.reply_err(b"rejected: invalid ResultMessage")
        else:
            query.reply(keys.result, b"ok")
        query.drop()

    with zenoh.open(session_config(router_config(endpoint))) as router:
        queryable = router.declare_queryable(keys.result, zenoh.handlers.Callback(
            on_result, indirect=False))
        worker = Worker(lambda wid: ZenohLink(endpoint, keys, wid), worker_id="w-1")
        try:
            sender = threading.Thread(target=worker._send_loop, daemon=True)
            sender.start()
            for message in (_result("refused.1"), _result("accepted.1"),
                            _result("refused.2"), None):
                worker.outbox.put(message)
            sender.join(timeout=20)  # a retried refusal would keep it busy for 5 minutes
            alive = sender.is_alive()
            time.sleep(1.0)  # a resend would come 0.5 s after the refusal
        finally:
            worker.stopping.set()
            worker.link.close()
            queryable.undeclare()
    assert not alive
    assert queries == ["refused.1", "accepted.1", "refused.2"]


def test_a_query_no_one_answers_in_time_gets_no_reply_not_a_refusal() -> None:
    """Zenoh ends a query that times out with its own error reply ("Timeout"). The link
    leaves it out (common.wire.Link: no reply when nobody answered): the query may have
    reached a coordinator, which refused nothing, so the sender treats it as unanswered
    (retried, or reported as not acknowledged) instead of logging a refusal."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    keys = Keys()
    held: list[zenoh.Query] = []  # answered too late: after the worker's timeout

    with zenoh.open(session_config(router_config(endpoint))) as router:
        queryable = router.declare_queryable(keys.result, zenoh.handlers.Callback(
            held.append, indirect=False))
        link = ZenohLink(endpoint, keys, "w-1")
        try:
            t0 = time.monotonic()
            replies = link.query(keys.result, b"{}", 0.3)
            waited = time.monotonic() - t0
        finally:
            for query in held:
                query.drop()
            link.close()
            queryable.undeclare()
    assert len(held) == 1 and replies == []
    assert 0.3 <= waited < 2.0
