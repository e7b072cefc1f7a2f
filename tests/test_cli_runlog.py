"""`plumeforge up`'s log: a line per run event by run name, a progress line every 10
generations or 30 s, the end with its validation (issue 20 item 4)."""

from __future__ import annotations

from plumeforge.cli._runlog import RunLog
from services.store import MemoryStore, RunRecord, ValidationRecord


def _generation(run_id: str, g: int) -> dict[str, object]:
    return {"run_id": run_id, "generation": g, "best_fitness": 1.0 / (g + 1), "mean_size": 20.0,
            "evaluations": 100, "seconds": 0.5}


def test_a_run_logs_its_start_every_tenth_generation_and_its_validated_end() -> None:
    store, lines, now = MemoryStore(), list[str](), [0.0]
    store.create_run(RunRecord("r1", "g1_stable", {"generations": 25}, 0, "queued", 0.0, 0.0))
    log = RunLog(store, lines.append, clock=lambda: now[0])
    log.event("run_status", {"run_id": "r1", "status": "running"})
    for g in range(25):
        now[0] += 1.0
        log.event("generation", _generation("r1", g))
    store.add_validation(ValidationRecord("r1", 24, {"success_rate": 0.8, "instances": 30,
                                                     "median_duration_s": 212.5}, 0.0))
    store.set_run_status("r1", "finished")
    log.event("run_status", {"run_id": "r1", "status": "finished"})
    assert lines[0] == "run g1_stable started (r1): 25 generations"
    assert [line.split(",")[0] for line in lines[1:-1]] == [
        f"run g1_stable: generation {g}/25" for g in (1, 11, 21, 25)]
    assert lines[-1].startswith("run g1_stable finished: ")
    assert lines[-1].endswith("validation success rate 80.0% on 30 instance(s), "
                              "median duration 212.5 s")


def test_a_slow_run_logs_every_30_seconds_and_workers_and_failures_show() -> None:
    store, lines, now = MemoryStore(), list[str](), [0.0]
    store.create_run(RunRecord("r2", "slow", {"generations": 100}, 0, "queued", 0.0, 0.0))
    log = RunLog(store, lines.append, clock=lambda: now[0])
    for g in range(4):
        log.event("generation", _generation("r2", g))
        now[0] += 20.0  # generations 20 s apart: a line every other one
    log.event("worker_left", {"worker_id": "w1"})
    store.set_run_status("r2", "failed", "a job failed 5 times")
    log.event("run_status", {"run_id": "r2", "status": "failed"})
    assert [line.split(",")[0] for line in lines[:2]] == [
        "run slow: generation 1/100", "run slow: generation 3/100"]
    assert lines[2:] == ["worker left: w1", "run slow failed: a job failed 5 times"]
