"""Faults with real processes: a worker killed, the coordinator killed, the router restarted.

Each run must end with exactly the numbers of an uninterrupted in-process run,
every individual stored once.
"""

from __future__ import annotations

import signal
from pathlib import Path

import pytest

from services.store import open_store
from tests.services.procs import (
    api_serving,
    cache_hits_per_generation,
    committed_generations,
    free_port,
    individuals_per_generation,
    jobs_held,
    last_json,
    local_reference,
    max_job_attempt,
    spawn,
    stop,
    wait_for,
    write_experiment,
)

pytestmark = pytest.mark.slow

SLOW = {"name": "slowish", "population": 240, "generations": 6, "evaluations": 8}


def _check(tmp: Path, db: Path, out: Path, reference: dict) -> None:
    (summary,) = last_json(out)
    assert summary["status"] == "finished"
    assert summary["best_fitness"] == reference["best_fitness"]
    assert summary["population_sha256"] == reference["population_sha256"]
    assert summary["genome_sha256"] == reference["genome_sha256"]  # as `evolve --json` says
    per_gen = individuals_per_generation(db)
    assert sorted(per_gen) == list(range(SLOW["generations"]))
    first = per_gen[0][0]
    for _generation, (rows, distinct) in per_gen.items():
        assert rows == distinct  # no individual counted twice
    assert first == SLOW["population"]
    _check_job_rows(db, summary["run_id"])


def _check_job_rows(db: Path, run_id: str) -> None:
    """A finished run's job rows: all done; each individual of each generation in one,
    but for those the evaluation cache answered."""
    store = open_store(db)
    try:
        jobs = store.list_jobs(run_id)
    finally:
        store.close()
    assert {j.state for j in jobs} == {"done"}
    hits = cache_hits_per_generation(db)
    for generation, (rows, _) in individuals_per_generation(db).items():
        indices = sorted(i for j in jobs if j.generation == generation for i in j.indices)
        assert len(set(indices)) == len(indices) and set(indices) <= set(range(rows))
        assert len(indices) + hits[generation] == rows, generation


def test_worker_killed_mid_generation(tmp_path: Path) -> None:
    exp = write_experiment(tmp_path, **SLOW)
    reference = local_reference(exp)
    db, port, api = tmp_path / "run.db", free_port(), free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    up = spawn("up", "--workers", "0", "--db", str(db), "--zenoh", endpoint, "--submit",
               str(exp), "--exit-when-done", "--json", "--port", str(api), log=tmp_path / "up")
    wait_for(lambda: api_serving(api), 120, "the API")  # before the run can start
    workers = [spawn("worker", "--connect", endpoint, "--processes", "1",
                     log=tmp_path / "worker0")]
    try:
        wait_for(lambda: committed_generations(db) >= 1, 600, "generation 0")
        # a second worker joins; the first, alone until now, is busy with generation 1
        workers.append(spawn("worker", "--connect", endpoint, "--processes", "1",
                             log=tmp_path / "worker1"))
        wait_for(lambda: jobs_held(api, workers[0]) >= 1, 60, "worker 0 to hold a job")
        stop(workers[0], signal.SIGKILL)  # kill -9 in the middle of a generation
        assert committed_generations(db) < SLOW["generations"]
        assert up.wait(600) == 0, (tmp_path / "up.err").read_text()[-3000:]
    finally:
        for p in [up, *workers]:
            stop(p)
    _check(tmp_path, db, tmp_path / "up.out", reference)
    assert max_job_attempt(db) >= 2  # the dead worker's jobs were handed out again


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["kill-9", "sigterm"])
def test_coordinator_stopped_and_restarted(tmp_path: Path, sig: int) -> None:
    """kill -9 (a crash) or SIGTERM (a clean stop): either way the next `up` resumes."""
    exp = write_experiment(tmp_path, **SLOW)
    reference = local_reference(exp)
    db, port = tmp_path / "run.db", free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    worker = spawn("worker", "--connect", endpoint, "--processes", "1", log=tmp_path / "worker")
    first = spawn("up", "--workers", "0", "--db", str(db), "--zenoh", endpoint, "--submit",
                  str(exp), "--exit-when-done", "--json", log=tmp_path / "up1")
    try:
        wait_for(lambda: committed_generations(db) >= 2, 600, "two generations")
        stop(first, sig)
        assert committed_generations(db) < SLOW["generations"]
        second = spawn("up", "--workers", "0", "--db", str(db), "--zenoh", endpoint,
                       "--exit-when-done", "--json", log=tmp_path / "up2")
        try:
            assert second.wait(600) == 0, (tmp_path / "up2.err").read_text()[-3000:]
        finally:
            stop(second)
    finally:
        stop(first)
        stop(worker)
    _check(tmp_path, db, tmp_path / "up2.out", reference)


def test_router_restart_does_not_lose_the_run(tmp_path: Path) -> None:
    exp = write_experiment(tmp_path, **SLOW)
    reference = local_reference(exp)
    db, port = tmp_path / "run.db", free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    router = spawn("router", "--listen", endpoint, log=tmp_path / "router1")
    up = spawn("up", "--workers", "0", "--router", endpoint, "--db", str(db), "--submit",
               str(exp), "--exit-when-done", "--json", log=tmp_path / "up")
    worker = spawn("worker", "--connect", endpoint, "--processes", "1", log=tmp_path / "worker")
    try:
        wait_for(lambda: committed_generations(db) >= 1, 600, "generation 0")
        stop(router, signal.SIGKILL)
        assert committed_generations(db) < SLOW["generations"]
        router = spawn("router", "--listen", endpoint, log=tmp_path / "router2")
        assert up.wait(600) == 0, (tmp_path / "up.err").read_text()[-3000:]
    finally:
        for p in (up, worker, router):
            stop(p)
    _check(tmp_path, db, tmp_path / "up.out", reference)
