"""The pull queue's rules, in-process (the Zenoh path is tested in test_service_*.py)."""

from __future__ import annotations

import json
import math
import time

from common.wire import ItemResult, JobItem, JobMessage, ResultMessage
from services.coordinator import Dispatcher, Job, PendingQuery


def _job(jid: str, indices: list[int], done: list, lease: float = 60.0,
         failed: list | None = None, fitness_range: tuple[float, float] = (0.0, 3.0),
         run_id: str = "r") -> Job:
    msg = JobMessage(job_id=jid, attempt=1, run_id=run_id, generation=0, experiment="{}",
                     items=[JobItem(index=i, payload={}) for i in indices])
    return Job(msg, lambda job, m: done.append((job.job_id, m.attempt, m.worker_id)), lease,
               fitness_range, None if failed is None else lambda job, why: failed.append(why))


def _dispatcher(*live: str, **kwargs: int) -> Dispatcher:
    d = Dispatcher(**kwargs)  # type: ignore[arg-type]
    for worker in live:
        d.worker_joined(worker)
    return d


def _poll(d: Dispatcher, worker: str, got: list, hold: float = 5.0) -> None:
    d.poll(PendingQuery(worker, got.append, time.time() + hold))


def _ticket(answer: bytes) -> str:
    return str(json.loads(answer)["ticket"])


def _result(jid: str, attempt: int, worker: str, indices: list[int], ticket: str,
            fitness: float | None = None) -> ResultMessage:
    return ResultMessage(job_id=jid, attempt=attempt, worker_id=worker, ticket=ticket,
                         results=[ItemResult(index=i, fitness=float(i) if fitness is None
                                             else fitness) for i in indices])


def test_polls_are_held_until_work_arrives_and_expire_empty() -> None:
    d, done, got = _dispatcher("w1", "w2"), [], []
    _poll(d, "w1", got)
    assert got == []
    d.submit([_job("j1", [0, 1], done)])
    assert len(got) == 1 and b'"job_id":"j1"' in got[0]
    late: list = []
    _poll(d, "w2", late, hold=0.0)
    d.reap()
    assert late == [b""]  # nothing to do: the held poll is answered empty


def test_only_the_current_attempt_counts() -> None:
    d, done, got = _dispatcher("w1", "w2", "w3"), [], []
    d.submit([_job("j1", [0, 1], done)])
    _poll(d, "w1", got)
    first = _ticket(got[0])
    assert d.worker_left("w1") == 1  # its token vanished: the job goes back as attempt 2
    assert d.result(_result("j1", 2, "w2", [0, 1], first)).startswith(
        "ignored: attempt 2 is not handed out")
    _poll(d, "w2", got)
    assert b'"attempt":2' in got[1]
    second = _ticket(got[1])
    assert len({first, second}) == 2 and len(second) == 32
    assert d.result(_result("j1", 1, "w1", [0, 1], first)).startswith("ignored: stale attempt")
    # w2's id with w1's old ticket, or a made-up one: whoever is not w2's session
    assert d.result(_result("j1", 2, "w2", [0, 1], first)).startswith("ignored: wrong ticket")
    assert d.result(_result("j1", 2, "w2", [0, 1], "f" * 32)).startswith("ignored: wrong ticket")
    wrong = d.result(_result("j1", 2, "w3", [0, 1], second))
    assert wrong.startswith("ignored: wrong worker (job taken by w2)")
    assert d.result(_result("j1", 2, "w2", [0, 1], second)) == "ok"
    assert d.result(_result("j1", 2, "w2", [0, 1], second)).startswith("ignored: unknown")
    assert d.result(_result("nope", 1, "w2", [0], second)).startswith("ignored: unknown")
    assert done == [("j1", 2, "w2")]
    assert d.rejected["stale attempt"] == 1 and d.rejected["unknown or finished job"] == 2
    assert d.rejected["wrong ticket"] == 2


def test_pollers_without_a_live_token_are_held_and_given_nothing() -> None:
    d, done, ghost, real = _dispatcher("w1"), [], [], []
    d.submit([_job("j1", [0], done)])
    _poll(d, "ghost", ghost, hold=0.05)
    assert ghost == [] and d.snapshot()["pending"] == 1
    time.sleep(0.06)
    d.reap()
    assert ghost == [b""]  # held, then answered empty
    _poll(d, "late", real)
    assert real == []
    d.worker_joined("late")  # its token comes up after its first poll: served at once
    assert len(real) == 1 and b'"job_id":"j1"' in real[0]


def test_a_wrong_result_from_the_holder_is_refused_and_the_job_goes_again() -> None:
    d, done, got = _dispatcher("w1", "w2", max_attempts=10), [], []
    d.submit([_job("j1", [0, 1], done, fitness_range=(0.0, 3.0))])
    for attempt, (worker, fitness) in enumerate([("w1", math.inf), ("w2", math.nan),
                                                 ("w1", -0.5), ("w2", 3.5)], start=1):
        _poll(d, worker, got)
        ack = d.result(_result("j1", attempt, worker, [0, 1], _ticket(got[-1]), fitness))
        assert ack.startswith("rejected: fitness"), ack
        assert d.snapshot()["pending"] == 1  # queued again at once, not at lease expiry
    _poll(d, "w1", got)
    assert d.result(_result("j1", 5, "w1", [0], _ticket(got[-1]))).startswith(
        "rejected: results do not match")
    _poll(d, "w2", got)
    bad_metric = _result("j1", 6, "w2", [0, 1], _ticket(got[-1]), 1.0).model_copy(update={
        "results": [ItemResult(index=0, fitness=1.0, metrics=[{"time_s": math.nan}]),
                    ItemResult(index=1, fitness=1.0)]})
    assert d.result(bad_metric).startswith("rejected: a metric of individual 0")
    assert done == []


def test_a_job_fails_after_max_attempts_but_releases_do_not_count() -> None:
    d, done, failed, got = _dispatcher("w1", max_attempts=3), [], [], []
    d.submit([_job("j1", [0], done, failed=failed)])
    for attempt in range(1, 6):
        _poll(d, "w1", got)
        error = "released" if attempt % 2 else "ValueError: boom"
        message = ResultMessage(job_id="j1", attempt=attempt, worker_id="w1",
                                ticket=_ticket(got[-1]), released=attempt % 2 == 1,
                                error=None if attempt % 2 else error)
        assert d.result(message) == "ok"
        assert failed == []  # attempts 1, 3, 5 released; 2 and 4 failed
    d.reap()
    _poll(d, "w1", got)
    msg = ResultMessage(job_id="j1", attempt=6, worker_id="w1", ticket=_ticket(got[-1]),
                        error="ValueError: boom")
    assert d.result(msg) == "ok"
    assert failed == ["job j1 failed 3 attempt(s); the last: ValueError: boom"]
    assert d.snapshot()["pending"] == 0 and d.snapshot()["in_flight"] == 0
    assert done == []


def test_expired_leases_requeue_and_released_jobs_go_back_first() -> None:
    d, done, got = _dispatcher("w1", "w2"), [], []
    d.submit([_job("a", [0], done, lease=0.0), _job("b", [1], done)])
    _poll(d, "w1", got)
    _poll(d, "w1", got)
    d.reap()  # a's lease (0 s) has run out: a is queued again, ahead of any new job
    d.submit([_job("c", [2], done)])
    _poll(d, "w2", got)
    assert b'"job_id":"a","attempt":2' in got[2]
    release = ResultMessage(job_id="b", attempt=1, worker_id="w1", ticket=_ticket(got[1]),
                            released=True)
    assert d.result(release) == "ok"
    _poll(d, "w2", got)
    assert b'"job_id":"b","attempt":2' in got[3]
    snap = d.snapshot()
    assert snap["pending"] == 1 and snap["in_flight"] == 2  # c waits; a and b on w2


def test_cancel_forgets_jobs_and_their_late_results() -> None:
    d, done, got = _dispatcher("w1"), [], []
    d.submit([_job("a", [0], done), _job("b", [1], done)])
    _poll(d, "w1", got)
    d.cancel({"a", "b"})
    assert d.result(_result("a", 1, "w1", [0], _ticket(got[0]))).startswith("ignored: unknown")
    _poll(d, "w1", got, hold=0.0)
    d.reap()
    assert done == [] and got[-1] == b""


def _taken(got: list[bytes]) -> list[str]:
    return [str(json.loads(answer)["job_id"]) for answer in got]


def test_runs_share_the_workers_round_robin() -> None:
    """A small run queued behind a big run's generation is served at once, in turn."""
    d, done, got = _dispatcher("w1"), [], []
    d.submit([_job(f"big{k}", [k], done, run_id="big") for k in range(6)])
    d.submit([_job(f"small{k}", [k], done, run_id="small") for k in range(2)])
    for _ in range(8):
        _poll(d, "w1", got)
    assert _taken(got) == ["big0", "small0", "big1", "small1", "big2", "big3", "big4", "big5"]
    assert d.snapshot()["pending"] == 0


def test_a_requeued_job_goes_first_and_cancel_forgets_one_runs_jobs() -> None:
    d, done, got = _dispatcher("w1", "w2"), [], []
    d.submit([_job(f"a{k}", [k], done, run_id="a") for k in range(3)])
    d.submit([_job(f"b{k}", [k], done, run_id="b") for k in range(3)])
    _poll(d, "w2", got)  # a0 goes to w2, which then vanishes
    assert d.worker_left("w2") == 1
    taken: list[bytes] = []
    for _ in range(3):
        _poll(d, "w1", taken)
    assert _taken(taken) == ["a0", "b0", "a1"]  # lost work first, then in turn
    d.cancel({"b1", "b2"})
    assert d.snapshot()["pending"] == 1
    _poll(d, "w1", taken)
    assert _taken(taken)[-1] == "a2"
