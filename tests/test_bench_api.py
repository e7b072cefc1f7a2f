"""`plumeforge bench api`: a short load on a real `plumeforge up` (SQLite; PostgreSQL in the
slow set), what it counts as an error, and no figure from a stack that did not come up.

Latencies are wall-clock figures, so nothing here asserts their size: the test checks that
every figure comes from requests and events that happened, that nothing failed, and that
the bench left no run and no `up` behind.
"""

from __future__ import annotations

import asyncio
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import httpx
import pytest

from plumeforge.cli._bench_api import (
    BenchError,
    _follow,
    _Stats,
    _timed,
    backend_of,
    bench_api,
)
from services.store import open_store

KEYS = {"backend", "seconds", "requests", "errors", "p50_ms", "p95_ms", "p99_ms", "events",
        "events_missed", "events_lag_ms_p95", "runs", "generations_committed", "per_endpoint"}
ENDPOINTS = {"POST /api/runs", "GET /api/runs", "GET /api/runs/{id}/generations",
             "GET /api/workers"}


def _processes_naming(text: str) -> list[int]:
    """The pids whose command line holds `text` (an `up` left running on that store)."""
    pids = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            if text.encode() in cmdline.read_bytes():
                pids.append(int(cmdline.parent.name))
        except OSError:
            continue
    return pids


def _bench(db: str) -> dict[str, Any]:
    done = subprocess.run([sys.executable, "-m", "plumeforge", "bench", "api", "--json",
                           "--seconds", "4", "--runs", "3", "--sse", "3", "--pollers", "2",
                           "--poll-interval", "0.2", "--db", db],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    out: dict[str, Any] = json.loads(done.stdout.splitlines()[-1])
    return out


@pytest.mark.slow
def test_a_short_load_counts_requests_events_and_no_error(tmp_path: Path) -> None:
    """On SQLite (the PostgreSQL store passes the same contract and a whole `up` run:
    tests/services/test_store_contract.py, test_postgres_up.py; `bench api
    --postgres-temp` was measured by hand, docs/measurements/api-load.md)."""
    backend, db = "sqlite", str(tmp_path / "bench.db")
    out = _bench(db)
    assert out.keys() >= KEYS and out["backend"] == backend
    assert out["errors"] == 0, out["error_kinds"]
    assert out["requests"] > 0 and out["events"] > 0 and out["generation_events"] > 0
    assert out["p50_ms"] > 0 and out["p95_ms"] >= out["p50_ms"] and out["p99_ms"] >= out["p95_ms"]
    assert out["events_lag_ms_p95"] is not None and out["events_lag_ms_p95"] > 0
    # every endpoint was timed, and the total is the sum of the endpoints'
    assert out["per_endpoint"].keys() == ENDPOINTS
    assert out["requests"] == sum(e["requests"] for e in out["per_endpoint"].values())
    assert out["per_endpoint"]["POST /api/runs"]["requests"] == out["runs"] == 3
    # the 3 runs ran, every one was cancelled and deleted, and the bench stopped its `up`
    assert out["runs_cancelled"] == 3 and out["generations_committed"] >= 3
    assert [r for r in open_store(db).list_runs() if r.name == "bench-api"] == []
    assert _processes_naming(db) == []


def test_what_counts_as_an_error() -> None:
    committed = time.time() - 0.2  # a generation committed 200 ms before it is sent
    generation = json.dumps({"run_id": "r", "generation": 0, "committed_at": committed})
    sse = (": connected\n\nid: 1\nevent: run_status\ndata: {\"run_id\": \"r\"}\n\n"
           f"id: 3\nevent: generation\ndata: {generation}\n\n")  # event 2 was dropped

    def answer(req: httpx.Request) -> httpx.Response:
        if req.url.path == "/api/events":
            return httpx.Response(200, text=sse)  # then the stream ends: a disconnect
        return httpx.Response(503 if req.url.path == "/api/workers" else 200, json=[])

    async def load() -> _Stats:
        stats, connected = _Stats(), [0]
        async with httpx.AsyncClient(transport=httpx.MockTransport(answer),
                                     base_url="http://test") as client:
            await _follow(client, stats, connected, asyncio.Event())
            assert connected == [1]
            for path in ("/api/runs", "/api/workers"):
                await _timed(client, stats, f"GET {path}", "GET", path)
        return stats

    stats = asyncio.run(load())
    assert stats.events == 2 and stats.missed == 1
    assert len(stats.lag_ms) == 1 and stats.lag_ms[0] >= 200
    assert dict(stats.errors) == {"SSE: the stream ended": 1, "GET /api/workers: 503": 1}
    assert {k: len(v) for k, v in stats.ms.items()} == {"GET /api/runs": 1,
                                                        "GET /api/workers": 1}


def test_no_figure_from_a_service_that_does_not_come_up() -> None:
    with pytest.raises(BenchError, match=r"^up exited \(1\):"):  # nothing listens on port 1
        bench_api(seconds=1, db="postgresql+psycopg://nobody@127.0.0.1:1/none")


@pytest.mark.parametrize(("db", "backend"), [
    ("plumeforge.db", "sqlite"), ("sqlite:////tmp/x.db", "sqlite"), ("memory", "memory"),
    ("postgresql+psycopg://u@h/db", "postgresql"), ("postgresql://u@h/db", "postgresql")])
def test_the_backend_is_what_the_db_value_opens(db: str, backend: str) -> None:
    assert backend_of(db) == backend


def test_db_and_postgres_temp_together_are_refused() -> None:
    from typer.testing import CliRunner

    from plumeforge.cli import build_app

    result = CliRunner().invoke(build_app(), ["bench", "api", "--db", "x.db",
                                              "--postgres-temp"])
    assert result.exit_code == 2 and "--postgres-temp" in result.output, result.output
    assert "give --db or --postgres-temp, not both" in result.output
