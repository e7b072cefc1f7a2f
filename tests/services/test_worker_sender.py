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
