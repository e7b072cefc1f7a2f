"""Hostile clients on the real path (a `plumeforge up` process, real Zenoh, real uvicorn).

Each attack runs against a live run; the run must still end with exactly the
numbers of an undisturbed in-process run (`evolve --local`).
"""

from __future__ import annotations

import math
import os
import signal
import sqlite3
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from tests.services.attacker import Attacker
from tests.services.procs import (
    Up,
    alive,
    cache_hits_per_generation,
    children,
    is_worker,
    local_reference,
    spawn,
    stop,
    wait_for,
)

pytestmark = pytest.mark.slow

EXP = {"name": "hard", "algorithm": "g1", "environment": "stable", "start": "corner",
       "fitness": "F2", "evaluations": 3, "population": 200, "generations": 4, "seed": 11,
       "validation_instances": 3}


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> list[float]:
    path = tmp_path_factory.mktemp("ref") / "hard.yaml"
    path.write_text(yaml.safe_dump(EXP))
    return list(local_reference(path)["best_fitness"])


@pytest.fixture(scope="module")
def up(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Up]:
    # the attacks below fail attempts on purpose: more than the default 5 per job
    stack = Up(tmp_path_factory.mktemp("up"), "--workers", "1", "--max-attempts", "50")
    try:
        wait_for(lambda: stack.workers()["live_processes"] == 1, 300, "the local worker")
        yield stack
    finally:
        stack.close()


def _real_worker(attacker: Attacker) -> str:
    (worker,) = [w for w in attacker.live_workers() if w != attacker.worker_id]
    return worker


def test_a_result_under_a_live_workers_id_is_refused(up: Up, reference: list[float]) -> None:
    """Poll a job, release it, then hand in attempt + 1 as the worker that now holds it."""
    run_id = up.submit(EXP)
    replies: list[str] = []
    with Attacker(up.endpoint) as mallory:
        job = mallory.poll_until_job()
        released = mallory.result_of(job, 0.0, released=True)
        released["results"] = []
        assert mallory.send(released) == ["ok"]
        victim = _real_worker(mallory)
        forged = mallory.result_of(job.model_copy(update={"attempt": job.attempt + 1}), 0.0,
                                   worker_id=victim)
        end = time.time() + 60
        while time.time() < end:  # until the victim's own result has closed the job
            replies += mallory.send(forged)
            if replies[-1] == "ok" or "unknown or finished" in replies[-1]:
                break
            time.sleep(0.005)
    assert "ok" not in replies, replies
    assert any("ticket" in r for r in replies), replies[-5:]  # refused for the right reason
    assert up.wait(run_id)["status"] == "finished"
    assert up.best_fitness(run_id) == reference


def test_non_finite_or_out_of_range_fitness_is_refused(up: Up, reference: list[float]) -> None:
    """The holder of a job hands in a fitness F2 can never take: refused, the job re-run."""
    run_id = up.submit(EXP)
    replies = {}
    with Attacker(up.endpoint) as mallory:
        for fitness in (-math.inf, math.nan, math.inf, -0.5, 3.5, 1e6):
            job = mallory.poll_until_job()
            replies[repr(fitness)] = mallory.send(mallory.result_of(job, fitness))
    for fitness, reply in replies.items():
        assert len(reply) == 1 and reply[0].startswith("error: rejected: fitness"), (fitness,
                                                                                   reply)
    run = up.wait(run_id)
    assert run["status"] == "finished" and run["best_fitness"] is not None
    assert up.best_fitness(run_id) == reference
    assert up.workers()["bad_messages"] >= len(replies)


def test_pollers_without_a_liveliness_token_get_no_job(up: Up, reference: list[float]) -> None:
    run_id = up.submit({**EXP, "generations": 10})  # still running when the polls end
    got: dict[str, list[bytes | str]] = {}

    def ghost_poll(ghost: Attacker, worker_id: str) -> None:
        for _ in range(100):  # until the coordinator answers (routes to it are up)
            got[worker_id] = ghost.poll_replies(worker_id)
            if got[worker_id]:
                return
            time.sleep(0.2)

    held_with_work = 0  # samples: the 4 polls held while jobs wait to be taken
    # the earlier tests' attackers (tokens up, then closed) may still be in their grace
    wait_for(lambda: not up.workers()["workers"] or not any(
        w["unreachable"] for w in up.workers()["workers"]), 30, "earlier attackers gone")
    before = up.workers()["live_processes"]
    with Attacker(up.endpoint, token=False) as ghost:
        ids = [f"ghost-{k}" for k in range(4)]
        threads = [threading.Thread(target=ghost_poll, args=(ghost, w)) for w in ids]
        for t in threads:
            t.start()
        while any(t.is_alive() for t in threads):
            seen = up.workers()
            held_with_work += seen["held_polls"] >= len(ids) and seen["jobs_pending"] > 0
            time.sleep(0.1)
        seen = up.workers()
    assert got == {w: [b""] for w in ids}, got  # every poll held, then answered empty
    assert held_with_work > 0
    assert seen["live_processes"] == before == 1  # the local worker only: no ghost counts
    assert not [w for w in seen["workers"] if w["worker_id"].startswith("ghost")]
    assert up.wait(run_id)["status"] == "finished"
    assert up.best_fitness(run_id)[:len(reference)] == reference


def test_a_job_that_always_fails_fails_its_run(tmp_path: Path) -> None:
    """Every attempt ends in an evaluation error: after --max-attempts the run fails."""
    stack = Up(tmp_path, "--workers", "0", "--max-attempts", "3")
    try:
        run_id = stack.submit(EXP)
        errors = []
        with Attacker(stack.endpoint) as buggy:
            for _ in range(3):
                job = buggy.poll_until_job()
                errors += buggy.send(buggy.result_of(job, 0.0, error="ValueError: boom",
                                                     results=[]))
            run = stack.wait(run_id, timeout=60)
            assert buggy.poll(timeout=7) is None  # nothing of the failed run is handed out
    finally:
        stack.close()
    assert errors == ["ok"] * 3
    assert run["status"] == "failed"
    assert "failed 3 attempt(s)" in run["message"] and "ValueError: boom" in run["message"]


def test_local_workers_die_with_a_killed_up(tmp_path: Path) -> None:
    stack = Up(tmp_path, "--workers", "2")
    try:
        wait_for(lambda: stack.workers()["live_processes"] == 2, 300, "two local workers")
        workers = [p for p in children(stack.proc.pid) if is_worker(p)]
        assert len(workers) == 2
        stack.proc.kill()  # kill -9 of `up` alone, not of its process group
        stack.proc.wait(10)
        wait_for(lambda: not any(alive(p) for p in workers), 30, "the orphans to exit")
    finally:
        stack.close()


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
        wait_for(lambda: stack.workers()["live_processes"] == 1, 300, "the worker")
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
        wait_for(lambda: stack.workers()["live_processes"] == 1, 300, "the worker")
        (drained,) = [w["worker_id"] for w in stack.workers()["workers"]]
        run_id = stack.submit(EXP)
        wait_for(lambda: stack.workers()["jobs_in_flight"] >= 1, 300, "a job in flight")
        os.killpg(first.pid, signal.SIGTERM)
        assert first.wait(60) == 0
        wait_for(lambda: not {w["worker_id"]: w["live"] for w in stack.workers()["workers"]}[
            drained], 5, "the drained worker to leave")  # gone: no grace
        second = spawn("worker", "--connect", stack.endpoint, "--processes", "1",
                       log=tmp_path / "second")
        assert stack.wait(run_id)["status"] == "finished"
        assert stack.best_fitness(run_id) == reference
        counted = {w["worker_id"]: w["evaluations"] for w in stack.workers()["workers"]}
    finally:
        for p in (first, second):
            if p is not None:
                stop(p)
        stack.close()
    log = (tmp_path / "first.err").read_text()
    stopped = [line for line in log.splitlines() if "stopped after" in line]
    assert len(stopped) == 1, log[-2000:]
    evaluated = int(stopped[0].split("stopped after ")[1].split()[0])
    assert evaluated > 0 and counted[drained] == evaluated  # none of its work lost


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


def test_a_worker_exits_promptly_on_sigterm_when_the_coordinator_is_gone(
        tmp_path: Path) -> None:
    """kill -9 of `up` (and its router) mid-job, then SIGTERM: the worker finishes its job,
    gives its results up after a short retry, and exits 0 well before 20 s."""
    stack = Up(tmp_path, "--workers", "0")
    worker = spawn("worker", "--connect", stack.endpoint, "--processes", "1",
                   log=tmp_path / "worker")
    try:
        wait_for(lambda: stack.workers()["live_processes"] == 1, 300, "the worker")
        stack.submit({**EXP, "generations": 50})
        wait_for(lambda: stack.workers()["jobs_in_flight"] >= 1, 60, "a job in flight")
        stack.proc.kill()
        stack.proc.wait(10)
        os.killpg(worker.pid, signal.SIGTERM)
        assert worker.wait(20) == 0
    finally:
        stop(worker)
        stack.close()
    assert "gave up the result" in (tmp_path / "worker.err").read_text()
