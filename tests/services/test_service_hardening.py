"""Hostile clients on the real path (a `plumeforge up` process, real Zenoh, real uvicorn).

Each attack runs against a live run; the run must still end with exactly the
numbers of an undisturbed in-process run (`evolve --local`).
"""

from __future__ import annotations

import math
import os
import re
import signal
import sqlite3
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.services.attacker import Attacker
from tests.services.procs import (
    Up,
    alive,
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
def reference() -> list[float]:
    return list(local_reference(EXP)["best_fitness"])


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
    # the earlier tests' attackers (tokens up, then closed) may still be in their grace
    wait_for(lambda: not any(w["unreachable"] for w in up.workers()["workers"]), 30,
             "earlier attackers gone")
    before = up.workers()["live_processes"]
    run_id = up.submit({**EXP, "generations": 10})  # still running when the polls end
    got: dict[str, list[bytes | str]] = {}

    def ghost_poll(ghost: Attacker, worker_id: str) -> None:
        for _ in range(100):  # until the coordinator answers (routes to it are up)
            got[worker_id] = ghost.poll_replies(worker_id)
            if got[worker_id]:
                return
            time.sleep(0.2)

    held_with_work = 0  # samples: the 4 polls held while jobs wait to be taken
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


def test_a_worker_exits_promptly_on_sigterm_when_the_coordinator_is_gone(
        tmp_path: Path) -> None:
    """kill -9 of `up` (and its router) mid-job, then SIGTERM: the worker finishes its job,
    stops retrying its results after a short while, and exits 0 well before 20 s, saying
    once, at WARNING, which of them no coordinator acknowledged (no ERROR: nothing was
    refused, and a result that went out may have been taken)."""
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
    log = (tmp_path / "worker.err").read_text()
    # one line at most: the job in hand (one finished before the SIGTERM too, a prefetched
    # one's release, as timing has it); none when the kill fell between an acknowledged
    # job and the next one handed out (a window of milliseconds, wider on a loaded host)
    lines = [x for x in log.splitlines() if "no coordinator acknowledged" in x]
    assert len(lines) <= 1, log
    for line in lines:
        assert re.search(r" WARNING stopping: no coordinator acknowledged [1-9]\d* "
                         r"result\(s\) \(jobs? [^)]+\)", line), log
    assert " ERROR " not in log and "gave up" not in log, log
