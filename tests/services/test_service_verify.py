"""Workers that hold genuine jobs and hand in wrong results, as processes on the real Zenoh
path (`plumeforge up`, uvicorn, SQLite): each is caught in the generation it lies in, is
shown quarantined in GET /api/workers with none of its dropped results counted as its
evaluations, and the run ends with exactly the numbers of an undisturbed run. The
coordinator's default policy (every result's fitness recomputed from its metrics; a
worker's first 20 results, every new best and 2 % of the rest evaluated again) is the one
under test, and a liar the per-result check cannot see is caught by the sample,
generations later, and undone (docs/service.md, "Verified results")."""

from __future__ import annotations

import sqlite3
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from common.config import load_experiment
from tests.services.procs import (
    Up,
    cache_hits_per_generation,
    local_reference,
    spawn,
    stop,
    stored_outcome,
    wait_for,
    write_experiment,
)

pytestmark = pytest.mark.slow


def _wrong_worker(kind: str, endpoint: str, log: Path) -> subprocess.Popen[bytes]:
    out = open(log.with_suffix(".out"), "wb")  # noqa: SIM115 - closed with the process
    err = open(log.with_suffix(".err"), "wb")  # noqa: SIM115
    return subprocess.Popen([sys.executable, "-m", "tests.services.wrong_workers", kind,
                             endpoint], stdout=out, stderr=err, start_new_session=True)


def _counts(up: Up) -> dict[str, int]:
    return {w["worker_id"]: w["evaluations"] for w in up.workers()["workers"]}


def _rows(db: Path, sql: str) -> list[tuple[Any, ...]]:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
        return list(con.execute(sql).fetchall())


def _quarantined(up: Up) -> dict[str, str]:
    return {w["worker_id"]: w["quarantined"]["why"] for w in up.workers()["workers"]
            if w["quarantined"]}


def test_dishonest_and_garbage_workers_are_quarantined_and_the_run_is_unchanged(
        tmp_path: Path) -> None:
    path = write_experiment(tmp_path, name="verified", population=60, generations=3,
                            evaluations=2)
    reference = local_reference(path)
    up = Up(tmp_path, "--workers", "0")
    procs: list[subprocess.Popen[bytes]] = []
    try:
        # the dishonest worker alone at first: every job of generation 0 goes to it
        procs.append(_wrong_worker("dishonest", up.endpoint, tmp_path / "dishonest"))
        wait_for(lambda: up.workers()["live_processes"] == 1, 300, "the dishonest worker")
        (liar,) = [w["worker_id"] for w in up.workers()["workers"] if w["live"]]
        run_id = up.submit(load_experiment(path).model_dump(mode="json"))
        wait_for(lambda: liar in _quarantined(up), 300, "the dishonest worker quarantined")
        # then a buggy one, alone again: the generation's re-evaluated jobs go to it
        procs.append(_wrong_worker("garbage", up.endpoint, tmp_path / "garbage"))
        wait_for(lambda: len(_quarantined(up)) == 2, 300, "the garbage worker quarantined")
        caught = _quarantined(up)
        assert all("of generation 0:" in why for why in caught.values()), caught
        assert up.run(run_id)["generations_done"] == 0  # nothing of theirs was told
        # an honest worker finishes the run
        procs.append(spawn("worker", "--connect", up.endpoint, "--processes", "1",
                           log=tmp_path / "honest"))
        run = up.wait(run_id)
        assert run["status"] == "finished", up.stderr()
        assert up.best_fitness(run_id) == reference["best_fitness"]
        workers = up.workers()
        # both are caught by the per-result check, before any re-evaluation: the halved
        # fitness is not the mean of its metrics, the garbage has the wrong metric rows
        assert "is not the mean of its evaluations" in caught[liar]
        (garbage,) = set(caught) - {liar}
        assert "metric rows for 2 evaluations" in caught[garbage]
        trusted = [w["worker_id"] for w in workers["workers"] if w["live"] and not w["quarantined"]]
        assert len(trusted) == 1
        # the quarantined workers' results were all dropped, so none counts as theirs: the
        # honest worker's count is every evaluation of the run (the cache answered the rest)
        ((individuals,),) = _rows(up.db, "SELECT COUNT(*) FROM individuals")
        evaluated = individuals - sum(cache_hits_per_generation(up.db).values())
        wait_for(lambda: _counts(up)[trusted[0]] == evaluated, 30,
                 "the honest worker's evaluations saved")  # every 2 s
        assert _counts(up) == {**{worker_id: 0 for worker_id in caught}, trusted[0]: evaluated}
    finally:
        for p in procs:
            stop(p)
        up.close()
    assert stored_outcome(up.db, run_id)["population_sha256"] == reference["population_sha256"]


def test_a_patient_liar_caught_late_leaves_the_run_as_an_honest_run(tmp_path: Path) -> None:
    """The outside test's liar: 1 % of its results, 3 % better, never a new best, and here
    with metrics to match, so only the sample can see it. With the sample's key fixed
    (2: reproducible), its first lie (individual 33 of generation 2) is not sampled and
    reaches the populations of generations 2 to 5; a later one (individual 48 of
    generation 6) is. The run then goes back to generation 0, the liar's first unchecked
    result, and ends with exactly the undisturbed run's population."""
    path = write_experiment(tmp_path, name="patient", population=60, generations=8,
                            evaluations=2)
    reference = local_reference(path)
    up = Up(tmp_path, "--workers", "0", "--verify-fraction", "0.5", "--verify-probation", "20",
            "--verify-seed", "2")
    procs: list[subprocess.Popen[bytes]] = []
    try:
        procs.append(_wrong_worker("patient", up.endpoint, tmp_path / "patient"))
        wait_for(lambda: up.workers()["live_processes"] == 1, 300, "the patient liar")
        (liar,) = [w["worker_id"] for w in up.workers()["workers"] if w["live"]]
        run_id = up.submit(load_experiment(path).model_dump(mode="json"))
        wait_for(lambda: liar in _quarantined(up), 300, "the patient liar quarantined")
        assert "individual 48 of generation 6:" in _quarantined(up)[liar]
        procs.append(spawn("worker", "--connect", up.endpoint, "--processes", "1",
                           log=tmp_path / "honest"))
        run = up.wait(run_id)
        assert run["status"] == "finished", up.stderr()
        assert "went back to generation 0 (6 generation(s) discarded)" in up.stderr()
        assert up.best_fitness(run_id) == reference["best_fitness"]
    finally:
        for p in procs:
            stop(p)
        up.close()
    assert stored_outcome(up.db, run_id)["population_sha256"] == reference["population_sha256"]
