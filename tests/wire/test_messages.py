"""Wire messages: round trips, and every malformed input is a WireError."""

from __future__ import annotations

import json
import math

import pytest

from common.wire import (
    MAX_MESSAGE_BYTES,
    MAX_METRIC_KEYS,
    Hello,
    ItemResult,
    JobItem,
    JobMessage,
    ResultMessage,
    WireError,
    decode,
    encode,
)

T = "0123456789abcdef" * 2  # a ticket as the coordinator draws them


def test_round_trips_keep_infinity_and_payloads() -> None:
    job = JobMessage(job_id="r1.0.0.ab", attempt=2, run_id="r1", generation=3,
                     experiment="{}", items=[JobItem(index=4, payload={"sym": [1, 2],
                                                                      "par": [[None, 0.5]]})])
    assert decode(JobMessage, encode(job)) == job
    res = ResultMessage(job_id="r1.0.0.ab", attempt=2, worker_id="w-1", ticket=T,
                        results=[ItemResult(index=4, fitness=math.inf,
                                            metrics=[{"success": 1.0}])])
    back = decode(ResultMessage, encode(res))
    assert back.results[0].fitness == math.inf and back == res


@pytest.mark.parametrize("data", [
    b"\x00\xff garbage", b"", b"[]", b'{"job_id": "x"}',
    b'{"job_id":"a b","attempt":1,"worker_id":"w"}',  # id with a space
    b'{"job_id":"a","attempt":0,"worker_id":"w"}',  # attempt < 1
    b'{"job_id":"a","attempt":1,"worker_id":"w","extra":1}',  # unknown field
    b'{"protocol":99,"job_id":"a","attempt":1,"worker_id":"w"}',
    b'{"job_id":"a","attempt":1,"worker_id":"w"}',  # no ticket
    b'{"job_id":"a","attempt":1,"worker_id":"w","ticket":"not-a-ticket"}',
    b'{"job_id":"a","attempt":1,"worker_id":"w","ticket":"%s","seconds":NaN}' % T.encode(),
])
def test_malformed_results_are_wire_errors(data: bytes) -> None:
    with pytest.raises(WireError):
        decode(ResultMessage, data)


def test_oversized_messages_are_refused_before_parsing() -> None:
    with pytest.raises(WireError, match="exceeds"):
        decode(Hello, b" " * (MAX_MESSAGE_BYTES + 1))
    with pytest.raises(WireError, match="empty"):
        decode(Hello, None)


def test_a_poll_carries_its_workers_finished_jobs() -> None:
    results = [ResultMessage(job_id=f"r1.0.{k}.ab", attempt=1, worker_id="w-1", ticket=T,
                             results=[ItemResult(index=k, fitness=0.5 * k)]) for k in range(3)]
    hello = Hello(worker_id="w-1", processes=2, results=results)
    back = decode(Hello, encode(hello))
    assert back == hello and [r.results[0].fitness for r in back.results] == [0.0, 0.5, 1.0]
    assert decode(Hello, encode(Hello(worker_id="w-1"))).results == []


def test_a_poll_carrying_another_workers_result_or_too_many_is_refused() -> None:
    other = ResultMessage(job_id="r1.0.0.ab", attempt=1, worker_id="w-2", ticket=T)
    data = encode(Hello(worker_id="w-1")).replace(b'"results":[]',
                                                  b'"results":[' + encode(other) + b"]")
    with pytest.raises(WireError, match="from worker 'w-2', the poll from 'w-1'"):
        decode(Hello, data)
    mine = encode(ResultMessage(job_id="r1.0.0.ab", attempt=1, worker_id="w-1", ticket=T))
    data = encode(Hello(worker_id="w-1")).replace(b'"results":[]',
                                                  b'"results":[' + b",".join([mine] * 65) + b"]")
    with pytest.raises(WireError, match="results"):
        decode(Hello, data)


def test_metric_maps_are_bounded_on_the_wire() -> None:
    """A result's metrics are a few named figures per evaluation: 20,000 junk keys (a
    1.3 MB result that would be stored with every individual) or a long key never
    decode."""
    def result(row: dict[str, float]) -> bytes:  # as a worker of its own making sends it
        return json.dumps({"job_id": "a", "attempt": 1, "worker_id": "w", "ticket": T,
                           "results": [{"index": 0, "fitness": 0.5, "metrics": [row]}]}
                          ).encode()

    decode(ResultMessage, result({f"k{i}": 0.0 for i in range(MAX_METRIC_KEYS)}))
    with pytest.raises(WireError, match="metrics"):
        decode(ResultMessage, result({f"junk{i}": float(i) for i in range(20_000)}))
    with pytest.raises(WireError, match="metrics"):
        decode(ResultMessage, result({f"k{i}": 0.0 for i in range(MAX_METRIC_KEYS + 1)}))
    with pytest.raises(WireError, match="metrics"):
        decode(ResultMessage, result({"x" * 33: 0.0}))
