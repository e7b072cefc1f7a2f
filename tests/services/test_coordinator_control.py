"""Pause, resume and cancel on a live coordinator with a worker, both in this process (the
in-process transport: the Zenoh path of the same controls is tests/api/test_runs.py's)."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from common.config import load_experiment
from plumeforge.local import local_coordinator
from services.coordinator import Coordinator, CoordinatorError
from services.store import WorkerRecord, open_store
from tests.services.procs import local_reference, wait_for, write_experiment


@pytest.fixture
def live(tmp_path: Path) -> Iterator[Coordinator]:
    with local_coordinator(open_store(tmp_path / "c.db"), workers=1) as coordinator:
        wait_for(lambda: coordinator.worker_processes() == 1, 300, "the worker")
        yield coordinator


def test_pause_then_resume_ends_identical(tmp_path: Path, live: Coordinator) -> None:
    path = write_experiment(tmp_path, name="pausable", population=120, generations=7)
    reference = local_reference(path)
    run_id = live.submit(load_experiment(path))
    wait_for(lambda: live.run(run_id).generations_done >= 2, 300, "two generations")
    live.pause(run_id)
    paused = live.run(run_id)
    assert paused.status == "paused" and paused.generations_done < 7
    time.sleep(1.0)
    assert live.run(run_id).generations_done == paused.generations_done  # nothing moves
    with pytest.raises(CoordinatorError, match="is paused, not running"):
        live.pause(run_id)
    live.resume(run_id)
    done = live.wait(run_id, timeout=300)
    assert done.status == "finished" and done.generations_done == 7
    best = [g.best_fitness for g in live.store.list_generations(run_id)]
    assert best == reference["best_fitness"]


def test_cancel_stops_a_run_and_refuses_bad_requests(tmp_path: Path, live: Coordinator) -> None:
    exp = load_experiment(write_experiment(tmp_path, name="doomed", population=120,
                                           generations=50))
    run_id = live.submit(exp)
    wait_for(lambda: live.run(run_id).generations_done >= 1, 300, "a generation")
    live.cancel(run_id)
    cancelled = live.run(run_id)
    assert cancelled.status == "cancelled"
    time.sleep(1.0)
    assert live.run(run_id).generations_done == cancelled.generations_done < 50
    with pytest.raises(CoordinatorError, match="already cancelled"):
        live.cancel(run_id)
    with pytest.raises(CoordinatorError, match="not paused"):
        live.resume(run_id)
    with pytest.raises(CoordinatorError, match="unknown run"):
        live.pause("no-such-run")
    assert live.dispatcher.snapshot()["pending"] == 0  # its jobs are gone


def test_generation_events_follow_their_commits(tmp_path: Path, live: Coordinator) -> None:
    """g + 1 is dispatched before g is committed; g's event still comes after g's commit,
    carries the stored row, and every job row ends `done`, each index once."""
    seen: list[tuple[dict[str, Any], int, dict[str, Any]]] = []
    forward = live._event

    def check(kind: str, data: dict[str, Any]) -> None:  # runs on the commit thread
        if kind == "generation":
            run = live.store.get_run(data["run_id"])
            stored = live.store.list_generations(data["run_id"])[-1]
            seen.append((data, run.generations_done, dataclasses.asdict(stored)))
        forward(kind, data)

    live._event = check  # type: ignore[method-assign]  # RunLoop gets it at launch
    exp = load_experiment(write_experiment(tmp_path, name="events", population=120,
                                           generations=4))
    run_id = live.submit(exp)
    assert live.wait(run_id, timeout=300).status == "finished"
    assert [d["generation"] for d, _, _ in seen] == [0, 1, 2, 3]
    assert [done for _, done, _ in seen] == [1, 2, 3, 4]  # committed, the next one not yet
    assert all(d == stored for d, _, stored in seen)
    jobs = live.store.list_jobs(run_id)
    assert {j.state for j in jobs} == {"done"}
    generations = live.store.list_generations(run_id)
    for g in range(4):  # each individual in one job, but for those the cache answered
        indices = sorted(i for j in jobs if j.generation == g for i in j.indices)
        individuals = len(live.store.list_individuals(run_id, g))
        assert len(set(indices)) == len(indices) and set(indices) <= set(range(individuals))
        assert len(indices) + generations[g].extra["cache_hits"] == individuals


def test_results_ride_on_the_workers_polls(tmp_path: Path, live: Coordinator) -> None:
    """A job costs one query: its result comes with the worker's next poll, except
    when no poll is about to go (the last job a worker holds in a generation)."""
    path = write_experiment(tmp_path, name="riders", population=120, generations=4)
    reference = local_reference(path)
    run_id = live.submit(load_experiment(path))
    assert live.wait(run_id, timeout=300).status == "finished"
    jobs = live.store.list_jobs(run_id)
    by_path = live.snapshot()["results_by_path"]
    assert sum(by_path.values()) == len(jobs) and all(j.state == "done" for j in jobs)
    assert by_path.get("result_key", 0) <= 4 * 2  # at most ~1 per generation (+ slack)
    assert by_path["poll"] >= len(jobs) - 8 and by_path["poll"] > 3 * 4
    best = [g.best_fitness for g in live.store.list_generations(run_id)]
    assert best == reference["best_fitness"]


def test_a_new_coordinator_closes_the_rows_left_open_and_a_returning_worker_reopens_its_own(
        tmp_path: Path) -> None:
    """Rows open in the store when a coordinator starts were left so by one that did not
    stop (kill -9): all are closed before any worker can register; a worker that comes back
    under its id (here local-0, of this coordinator's local workers) has an open row again,
    as this coordinator's."""
    store = open_store(tmp_path / "w.db")
    store.upsert_worker(WorkerRecord("gone-1", "elsewhere", 2, 10.0, None, 50, 1.0))
    store.upsert_worker(WorkerRecord("local-0", "here", 1, 20.0, None, 70, 2.0))
    started = time.time()
    with local_coordinator(store, workers=1) as coordinator:
        wait_for(lambda: [w.worker_id for w in store.list_workers(live_only=True)]
                 == ["local-0"], 30, "local-0 registered again")
        rows = {w.worker_id: w for w in store.list_workers()}
        assert coordinator.worker_processes() == 1
    gone, back = rows["gone-1"], rows["local-0"]
    assert gone.left_at is not None and gone.left_at >= started
    assert (gone.joined_at, gone.evaluations, gone.throughput) == (10.0, 50, 1.0)
    assert back.left_at is None and back.joined_at >= started and back.evaluations == 0
