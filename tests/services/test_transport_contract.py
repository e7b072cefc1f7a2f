"""The transport contract: the same rules over Zenoh (real sessions on a loopback router)
and over the in-process transport.

A coordinator (memory store, short poll hold) is given jobs directly; clients
are worker links (`common.wire.Link`: a ZenohLink with its liveliness token,
or an in-process link) or, for the presence-less cases, a bare sender (a
Zenoh session without a token, or a direct call into the gate).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import pytest
import zenoh

from common.wire import (
    Hello,
    ItemResult,
    JobItem,
    JobMessage,
    Keys,
    Link,
    Reply,
    ResultMessage,
    client_config,
    decode,
    encode,
    session_config,
)
from services.coordinator import (
    Coordinator,
    InProcessTransport,
    Job,
    Transport,
    ZenohTransport,
)
from services.store import MemoryStore
from tests.services.procs import free_port, wait_for
from workers import ZenohLink

KEYS = Keys("contract")
HOLD_S = 0.5


@dataclass
class Side:
    """One transport under test: its coordinator, and how clients reach it."""

    name: str
    coordinator: Coordinator
    link: Callable[[str], Link]  # a worker's link, presence up
    bare: Callable[[], Any]  # a sender with no presence: .query(key, payload, timeout)
    done: list[ResultMessage]


class _BareZenoh:
    def __init__(self, endpoint: str) -> None:
        self.session = zenoh.open(session_config(client_config(endpoint)))

    def query(self, key: str, payload: bytes, timeout: float) -> list[Reply]:
        return [Reply(ok=r.ok.payload.to_bytes()) if r.ok is not None else
                Reply(err=r.err.payload.to_bytes().decode())
                for r in self.session.get(key, payload=payload, timeout=timeout)]

    def close(self) -> None:
        self.session.close()


class _BareInProcess:
    """Calls into the gate as a transport would, for a sender without a link."""

    def __init__(self, transport: InProcessTransport) -> None:
        self.transport = transport

    def query(self, key: str, payload: bytes, timeout: float) -> list[Reply]:
        gate = self.transport.gate()
        if key == KEYS.result:
            return [gate.result(payload)]
        box: list[Reply] = []
        gate.poll(payload, lambda data: box.append(Reply(ok=data)),
                  lambda text: box.append(Reply(err=text)))
        end = time.monotonic() + timeout
        while not box and time.monotonic() < end:
            time.sleep(0.01)
        return box

    def close(self) -> None:
        pass


@pytest.fixture(params=["zenoh", "in-process"])
def side(request: pytest.FixtureRequest) -> Iterator[Side]:
    done: list[ResultMessage] = []
    closers: list[Any] = []
    transport: Transport
    if request.param == "zenoh":
        endpoint = f"tcp/127.0.0.1:{free_port()}"
        transport = ZenohTransport(KEYS, listen=endpoint)

        def link(wid: str) -> Link:
            return ZenohLink(endpoint, KEYS, wid)

        def bare() -> Any:
            return _BareZenoh(endpoint)
    else:
        transport = in_process = InProcessTransport(KEYS)

        def link(wid: str) -> Link:
            return in_process.link(wid)

        def bare() -> Any:
            return _BareInProcess(in_process)

    def tracked(make: Callable[..., Any]) -> Callable[..., Any]:
        def wrapper(*args: Any) -> Any:
            client = make(*args)
            closers.append(client)
            return client
        return wrapper

    coordinator = Coordinator(MemoryStore(), transport, hold_s=HOLD_S, max_attempts=3)
    try:
        yield Side(str(request.param), coordinator, tracked(link), tracked(bare), done)
    finally:
        for client in closers:
            client.close()
        coordinator.close()


def _submit(side: Side, job_id: str, indices: list[int], lease_s: float = 60.0) -> Job:
    message = JobMessage(job_id=job_id, attempt=1, run_id="r", generation=0,
                         experiment="{}", items=[JobItem(index=i, payload={}) for i in indices])
    job = Job(message, lambda j, m: side.done.append(m), lease_s, (0.0, 3.0))
    side.coordinator.dispatcher.submit([job])
    return job


def _hello(worker_id: str, results: list[ResultMessage] | None = None) -> bytes:
    return encode(Hello(worker_id=worker_id, host="h", pid=1, processes=1,
                        results=results or []))


def _poll(client: Any, worker_id: str, results: list[ResultMessage] | None = None,
          timeout: float = 5.0) -> list[Reply]:
    return list(client.query(KEYS.next_job, _hello(worker_id, results), timeout))


def _take(client: Any, worker_id: str) -> JobMessage:
    """Poll until a job comes (the presence may take a moment to reach the coordinator)."""
    end = time.monotonic() + 20
    while time.monotonic() < end:
        for reply in _poll(client, worker_id):
            if reply.ok:
                return decode(JobMessage, reply.ok)
    raise AssertionError(f"{worker_id} was handed no job")


def _result(job: JobMessage, worker_id: str, fitness: float = 1.0, **kw: Any) -> ResultMessage:
    return ResultMessage(job_id=job.job_id, attempt=job.attempt, worker_id=worker_id,
                         ticket=kw.pop("ticket", job.ticket),
                         results=[ItemResult(index=i.index, fitness=fitness)
                                  for i in job.items], seconds=0.1, **kw)


def _send(client: Any, message: ResultMessage | bytes) -> list[Reply]:
    data = message if isinstance(message, bytes) else encode(message)
    return list(client.query(KEYS.result, data, 5.0))


def test_a_live_worker_is_handed_the_job_and_its_result_counts(side: Side) -> None:
    _submit(side, "j1", [0, 1])
    link = side.link("w1")
    job = _take(link, "w1")
    assert job.job_id == "j1" and job.attempt == 1 and len(job.ticket) == 32
    assert _send(link, _result(job, "w1")) == [Reply(ok=b"ok")]
    assert [m.job_id for m in side.done] == ["j1"]
    assert side.coordinator.snapshot()["results_by_path"] == {"result_key": 1}
    wait_for(lambda: side.coordinator.worker_processes() == 1, 20, "w1 registered")


def test_a_result_rides_on_the_next_poll(side: Side) -> None:
    _submit(side, "j1", [0])
    link = side.link("w1")
    job = _take(link, "w1")
    replies = _poll(link, "w1", [_result(job, "w1")], timeout=HOLD_S * 4)
    assert replies == [Reply(ok=b"")]  # nothing left: the held poll ends empty
    assert [m.job_id for m in side.done] == ["j1"]
    assert side.coordinator.snapshot()["results_by_path"] == {"poll": 1}


def test_a_poll_without_presence_gets_nothing_however_long_jobs_wait(side: Side) -> None:
    _submit(side, "j1", [0])
    bare = side.bare()
    t0 = time.monotonic()
    assert _poll(bare, "ghost") == [Reply(ok=b"")]  # held to its end, answered empty
    assert time.monotonic() - t0 >= HOLD_S * 0.9
    assert side.coordinator.dispatcher.snapshot()["pending"] == 1
    assert side.coordinator.worker_processes() == 0  # never registered


def test_only_the_ticket_holder_answers_for_an_attempt(side: Side) -> None:
    _submit(side, "j1", [0])
    link = side.link("w1")
    job = _take(link, "w1")
    forged = _result(job, "w1", fitness=0.0, ticket="f" * 32)
    assert _send(side.bare(), forged) == [
        Reply(ok=b"ignored: wrong ticket (not the session this attempt was handed to)")]
    assert side.done == [] and side.coordinator.dispatcher.snapshot()["in_flight"] == 1
    assert _send(link, _result(job, "w1")) == [Reply(ok=b"ok")]
    assert side.done[0].results[0].fitness == 1.0


@pytest.mark.parametrize("fitness", [float("nan"), float("-inf"), 3.5])
def test_a_fitness_outside_the_range_is_refused_and_requeued(side: Side,
                                                             fitness: float) -> None:
    _submit(side, "j1", [0])
    link = side.link("w1")
    job = _take(link, "w1")
    (reply,) = _send(link, _result(job, "w1", fitness=fitness))
    assert reply.ok is None and reply.err is not None
    assert reply.err.startswith("rejected: fitness") and "outside [0.0, 3.0]" in reply.err
    assert side.coordinator.snapshot()["bad_messages"] == 1 and side.done == []
    again = _take(link, "w1")  # queued again at once, as the next attempt
    assert (again.job_id, again.attempt) == ("j1", 2) and again.ticket != job.ticket


@pytest.mark.parametrize("data", [b"", b"{not json", json.dumps({"protocol": 99}).encode(),
                                  b"x" * 100])
def test_a_malformed_message_is_refused_and_counted(side: Side, data: bytes) -> None:
    link = side.link("w1")
    (on_result,) = _send(link, data)
    (on_poll,) = list(link.query(KEYS.next_job, data, 5.0))
    for reply in (on_result, on_poll):
        assert reply.ok is None and reply.err is not None and reply.err.startswith("rejected")
    assert side.coordinator.snapshot()["bad_messages"] == 2


def test_a_worker_whose_presence_goes_loses_its_jobs_to_the_others(side: Side) -> None:
    _submit(side, "j1", [0, 1, 2])
    first = side.link("w1")
    job = _take(first, "w1")
    first.close()  # kill -9: the token (the link) goes, the job is in flight
    wait_for(lambda: side.coordinator.dispatcher.snapshot()["pending"] == 1, 30,
             "the job requeued")
    other = side.link("w2")
    again = _take(other, "w2")
    assert (again.job_id, again.attempt) == ("j1", 2)
    assert _send(other, _result(job, "w1")) == [  # the first holder's late result
        Reply(ok=b"ignored: stale attempt (1, current 2)")]
    assert _send(other, _result(again, "w2")) == [Reply(ok=b"ok")]
    assert [(m.job_id, m.attempt) for m in side.done] == [("j1", 2)]


def test_a_lease_that_runs_out_requeues_and_max_attempts_fails_the_job(side: Side) -> None:
    failed: list[str] = []
    job = _submit(side, "j1", [0], lease_s=0.3)
    job.on_failed = lambda j, why: failed.append(why)
    link = side.link("w1")
    attempts = [_take(link, "w1").attempt for _ in range(3)]  # never answered
    assert attempts == [1, 2, 3]
    wait_for(lambda: bool(failed), 10, "the job failed")
    assert failed == ["job j1 failed 3 attempt(s); the last: lease expired"]
