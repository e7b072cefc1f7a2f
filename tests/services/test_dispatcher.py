"""The pull queue's rules, in-process (the Zenoh path is tested in test_service_*.py)."""

from __future__ import annotations

import time

from common.wire import ItemResult, JobItem, JobMessage, ResultMessage
from services.coordinator import Dispatcher, Job, PendingQuery


def _job(jid: str, indices: list[int], done: list, lease: float = 60.0) -> Job:
    msg = JobMessage(job_id=jid, attempt=1, run_id="r", generation=0, experiment="{}",
                     items=[JobItem(index=i, payload={}) for i in indices])
    return Job(msg, lambda job, m: done.append((job.job_id, m.attempt, m.worker_id)), lease)


def _poll(d: Dispatcher, worker: str, got: list, hold: float = 5.0) -> None:
    d.poll(PendingQuery(worker, got.append, time.time() + hold))


def _result(jid: str, attempt: int, worker: str, indices: list[int]) -> ResultMessage:
    return ResultMessage(job_id=jid, attempt=attempt, worker_id=worker,
                         results=[ItemResult(index=i, fitness=float(i)) for i in indices])


def test_polls_are_held_until_work_arrives_and_expire_empty() -> None:
    d, done, got = Dispatcher(), [], []
    _poll(d, "w1", got)
    assert got == []
    d.submit([_job("j1", [0, 1], done)])
    assert len(got) == 1 and b'"job_id":"j1"' in got[0]
    late: list = []
    _poll(d, "w2", late, hold=0.0)
    d.reap()
    assert late == [b""]  # nothing to do: the held poll is answered empty


def test_only_the_current_attempt_counts() -> None:
    d, done, got = Dispatcher(), [], []
    d.submit([_job("j1", [0, 1], done)])
    _poll(d, "w1", got)
    assert d.worker_left("w1") == 1  # its token vanished: the job goes back as attempt 2
    _poll(d, "w2", got)
    assert b'"attempt":2' in got[1]
    assert d.result(_result("j1", 1, "w1", [0, 1])).startswith("ignored: stale attempt")
    wrong = d.result(_result("j1", 2, "w3", [0, 1]))
    assert wrong.startswith("ignored: wrong worker (job taken by w2)")
    assert d.result(_result("j1", 2, "w2", [0])).startswith("ignored: results do not match")
    assert d.result(_result("j1", 2, "w2", [0, 1])) == "ok"
    assert d.result(_result("j1", 2, "w2", [0, 1])).startswith("ignored: unknown")  # duplicate
    assert d.result(_result("nope", 1, "w2", [0])).startswith("ignored: unknown")
    assert done == [("j1", 2, "w2")]
    assert d.rejected["stale attempt"] == 1 and d.rejected["unknown or finished job"] == 2


def test_expired_leases_requeue_and_released_jobs_go_back_first() -> None:
    d, done, got = Dispatcher(), [], []
    d.submit([_job("a", [0], done, lease=0.0), _job("b", [1], done)])
    _poll(d, "w1", got)
    _poll(d, "w1", got)
    d.reap()  # a's lease (0 s) has run out: a is queued again, ahead of any new job
    d.submit([_job("c", [2], done)])
    _poll(d, "w2", got)
    assert b'"job_id":"a","attempt":2' in got[2]
    release = ResultMessage(job_id="b", attempt=1, worker_id="w1", released=True)
    assert d.result(release) == "ok"
    _poll(d, "w2", got)
    assert b'"job_id":"b","attempt":2' in got[3]
    snap = d.snapshot()
    assert snap["pending"] == 1 and snap["in_flight"] == 2  # c waits; a and b on w2


def test_cancel_forgets_jobs_and_their_late_results() -> None:
    d, done, got = Dispatcher(), [], []
    d.submit([_job("a", [0], done), _job("b", [1], done)])
    _poll(d, "w1", got)
    d.cancel({"a", "b"})
    assert d.result(_result("a", 1, "w1", [0])).startswith("ignored: unknown")
    _poll(d, "w1", got, hold=0.0)
    d.reap()
    assert done == [] and got[-1] == b""
