"""Liveness with real processes (a `plumeforge up`, real Zenoh, worker processes): a worker
frozen past its grace comes back with its row and counts; one stopped for 5 s carries on
within its grace (docs/service.md, "Failure handling"); one SIGTERMed drains; and
`worker --processes auto` counts the free cores. The run under load:
tests/services/test_service_load.py."""

from __future__ import annotations

import os
import signal
import sqlite3
import time
from pathlib import Path
from typing import Any

import pytest

from tests.services.procs import (
    Up,
    cache_hits_per_generation,
    local_reference,
    spawn,
    stop,
    wait_for,
)

pytestmark = pytest.mark.slow

EXP = {"name": "lively", "algorithm": "g1", "environment": "stable", "start": "corner",
       "fitness": "F2", "evaluations": 3, "population": 100, "generations": 4, "seed": 11,
       "validation_instances": 3}


@pytest.fixture(scope="module")
def reference() -> list[float]:
    return list(local_reference(EXP)["best_fitness"])


def _rows(db: Path, sql: str) -> list[tuple[Any, ...]]:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
        return list(con.execute(sql).fetchall())


def test_a_frozen_worker_comes_back_with_its_statistics(tmp_path: Path,
                                                        reference: list[float]) -> None:
    """SIGSTOP then SIGCONT of a worker: the same row, joined_at and counts kept; every
    evaluation of every stored individual counted once (but for those the evaluation cache
    answered); left_at written at shutdown."""
    stack = Up(tmp_path, "--workers", "0")
    worker = spawn("worker", "--connect", stack.endpoint, "--processes", "1",
                   log=tmp_path / "worker")
    try:
        wait_for(lambda: [w["live"] for w in stack.workers()["workers"]] == [True], 300,
                 "the worker's row")
        (before,) = stack.workers()["workers"]
        run_id = stack.submit({**EXP, "generations": 6})
        wait_for(lambda: stack.run(run_id)["generations_done"] >= 1, 300, "generation 0")
        os.killpg(worker.pid, signal.SIGSTOP)
        wait_for(lambda: stack.workers()["live_processes"] == 0, 60, "the frozen worker out")
        os.killpg(worker.pid, signal.SIGCONT)
        wait_for(lambda: stack.workers()["live_processes"] == 1, 60, "the worker back")
        assert stack.wait(run_id)["status"] == "finished"
        (after,) = stack.workers()["workers"]
    finally:
        stop(worker)
        stack.close()
    assert after["worker_id"] == before["worker_id"]
    assert after["joined_at"] == before["joined_at"]
    ((individuals,),) = _rows(stack.db, "SELECT COUNT(*) FROM individuals")
    assert _rows(stack.db, "SELECT COUNT(*) FROM generations") == [(6,)]
    hits = sum(cache_hits_per_generation(stack.db).values())
    rows = _rows(stack.db, "SELECT worker_id, left_at, evaluations FROM workers")
    assert [(w, e) for w, _, e in rows] == [(before["worker_id"], individuals - hits)]
    assert all(left is not None for _, left, _ in rows)  # written when `up` stopped


def test_a_worker_stopped_for_5_s_carries_on_within_its_grace(tmp_path: Path,
                                                              reference: list[float]) -> None:
    """SIGSTOP for 5 s, then SIGCONT: the link lease (2 s) runs out, but within the 10 s grace
    the worker is only unreachable, not gone: it keeps its jobs, none is queued again (every
    job done at its first attempt), it never leaves, and every evaluation counts once."""
    stack = Up(tmp_path, "--workers", "0")
    worker = spawn("worker", "--connect", stack.endpoint, "--processes", "1",
                   log=tmp_path / "worker")
    try:
        wait_for(lambda: stack.workers()["live_processes"] == 1
                 and len(stack.workers()["workers"]) == 1, 300, "the worker and its row")
        (before,) = stack.workers()["workers"]
        run_id = stack.submit(EXP)
        wait_for(lambda: stack.workers()["jobs_in_flight"] >= 1, 300, "a job in flight")
        os.killpg(worker.pid, signal.SIGSTOP)
        try:
            wait_for(lambda: stack.workers()["workers"][0]["unreachable"], 10,
                     "the lease to run out")
            time.sleep(max(0.0, 5.0 - 2.5))
            assert stack.workers()["workers"][0]["live"]  # unreachable, not left
        finally:
            os.killpg(worker.pid, signal.SIGCONT)
        wait_for(lambda: not stack.workers()["workers"][0]["unreachable"], 30, "it back")
        assert stack.wait(run_id)["status"] == "finished"
        assert stack.best_fitness(run_id) == reference
        seen = stack.workers()
    finally:
        stop(worker)
        stack.close()
    assert seen["back_within_grace"] == 1
    (after,) = seen["workers"]
    assert after["worker_id"] == before["worker_id"] and after["left_at"] is None
    assert _rows(stack.db, "SELECT MAX(attempt) FROM jobs") == [(1,)]  # nothing re-queued
    ((individuals,),) = _rows(stack.db, "SELECT COUNT(*) FROM individuals")
    hits = sum(cache_hits_per_generation(stack.db).values())
    ((evaluations,),) = _rows(stack.db, "SELECT evaluations FROM workers")
    assert evaluations == individuals - hits  # each evaluation counted once
    assert "left;" not in stack.log.with_suffix(".err").read_text()


def test_a_worker_drains_on_sigterm(tmp_path: Path, reference: list[float]) -> None:
    """SIGTERM while it holds a job: the worker finishes the job in hand, gives back the ones
    it prefetched, hands everything in and exits 0; every evaluation it made is counted by
    the coordinator (none thrown away), and it leaves at once (its process is gone)."""
    stack = Up(tmp_path, "--workers", "0")
    first = spawn("worker", "--connect", stack.endpoint, "--processes", "1",
                  "--log-level", "INFO", log=tmp_path / "first")
    second = None
    try:
        wait_for(lambda: stack.workers()["live_processes"] == 1
                 and len(stack.workers()["workers"]) == 1, 300, "the worker and its row")
        (drained,) = [w["worker_id"] for w in stack.workers()["workers"]]
        run_id = stack.submit({**EXP, "generations": 12})  # still going when it is stopped
        # at work: evaluations counted (saved every 2 s) and a job in hand
        wait_for(lambda: stack.workers()["workers"][0]["evaluations"] > 0
                 and stack.workers()["jobs_in_flight"] >= 1, 300, "the worker at work")
        os.killpg(first.pid, signal.SIGTERM)
        assert first.wait(60) == 0
        wait_for(lambda: not {w["worker_id"]: w["live"] for w in stack.workers()["workers"]}[
            drained], 5, "the drained worker to leave")  # gone: no grace
        second = spawn("worker", "--connect", stack.endpoint, "--processes", "1",
                       log=tmp_path / "second")
        assert stack.wait(run_id)["status"] == "finished"
        assert stack.best_fitness(run_id)[:len(reference)] == reference
        counted = {w["worker_id"]: w["evaluations"] for w in stack.workers()["workers"]}
    finally:
        for p in (first, second):
            if p is not None:
                stop(p)
        stack.close()
    log = (tmp_path / "first.err").read_text()
    stopped = [line for line in log.splitlines() if "stopped after" in line]
    assert len(stopped) == 1, log[-2000:]
    # every result and release was acknowledged: nothing to warn of, no error
    assert not [x for x in log.splitlines() if " WARNING " in x or " ERROR " in x], log
    evaluated = int(stopped[0].split("stopped after ")[1].split()[0])
    assert evaluated > 0 and counted[drained] == evaluated  # none of its work lost


def test_the_next_up_shows_a_killed_ups_workers_gone(tmp_path: Path) -> None:
    """kill -9 of up's whole process group writes no left_at: its worker's row stays open.
    The next `up` on the same SQLite file closes it as it starts, so GET /api/workers shows
    that worker gone, not live for ever."""
    first = Up(tmp_path, "--workers", "1")
    try:
        wait_for(lambda: first.workers()["live_processes"] == 1
                 and len(first.workers()["workers"]) == 1, 300, "the local worker's row")
        (before,) = first.workers()["workers"]
        os.killpg(first.proc.pid, signal.SIGKILL)
        first.proc.wait(10)
        killed = time.time()
    finally:
        first.close()
    wait_for(lambda: not _group_alive(first.proc.pid), 20, "every process of up to end")
    assert _rows(first.db, "SELECT worker_id, left_at FROM workers") == [
        (before["worker_id"], None)]  # as the killed coordinator left it
    second = Up(tmp_path, "--workers", "0")
    try:
        seen = second.workers()
        live = second.http.get("/api/workers?live=true").json()
    finally:
        second.close()
    (after,) = seen["workers"]
    assert after["worker_id"] == before["worker_id"] and after["live"] is False
    assert after["left_at"] >= killed and after["joined_at"] == before["joined_at"]
    assert seen["live_processes"] == 0 and live["workers"] == []


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def test_processes_auto_is_one_per_free_core() -> None:
    import typer

    from plumeforge.cli._worker_commands import free_cores, worker_processes

    cores = len(os.sched_getaffinity(0))
    assert free_cores() == max(1, cores - round(os.getloadavg()[0]))
    assert 1 <= worker_processes("auto") <= cores and worker_processes("AUTO") >= 1
    assert worker_processes("3") == 3
    for bad in ("0", "1025", "many", ""):
        with pytest.raises(typer.BadParameter, match=r"1\.\.1024, or auto"):
            worker_processes(bad)


