"""Pause, resume and cancel on a live coordinator (in this process) with a real worker."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from common.config import load_experiment
from services.coordinator import Coordinator, CoordinatorError
from services.store import open_store
from tests.services.procs import free_port, local_reference, spawn, stop, wait_for, write_experiment


@pytest.fixture
def live(tmp_path: Path) -> Iterator[Coordinator]:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    coordinator = Coordinator(open_store(tmp_path / "c.db"), listen=endpoint)
    worker = spawn("worker", "--connect", endpoint, "--processes", "1", log=tmp_path / "w")
    try:
        wait_for(lambda: coordinator.worker_processes() == 1, 300, "the worker")
        yield coordinator
    finally:
        stop(worker)
        coordinator.close()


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
