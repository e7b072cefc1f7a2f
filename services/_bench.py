"""`plumeforge bench service`: what the service costs over in-process evaluation.

- `service_efficiency`: evaluations per second of one experiment through a
  coordinator with 2 local worker processes, divided by the same run's
  evaluations per second with the in-process evaluator using 2 processes.
  Both on the same cores, generation 0 (warm-up) excluded, the service side
  timed from commit to commit, so dispatch, result handling, tell and the
  database commit are all counted. A run's rate is the median of its
  generations' rates, and each side's rate the median of `repeats` runs,
  local and service alternated. Medians, because this shared VM's speed
  jumps: one generation now and then takes 1.5-2x as long, and whole runs
  go at ~1,000 or ~1,350 evaluations/s; the best of N runs then compares
  one side's fast state with the other's slow one.
  `service_efficiency_best` is the ratio of the best runs, for comparison.
- `dispatch_evals_per_s`: no-op evaluations per second through the pull
  queue alone (jobs of 64 individuals, 2 worker processes): the transport's
  capacity.
"""

from __future__ import annotations

import itertools
import statistics
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from common.config import ExperimentConfig, load_experiment
from common.evolution import LocalEvaluator, evolve
from common.wire import JobItem, JobMessage, ResultMessage

__all__ = ["bench_service"]


def _port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _rate(generations: list[tuple[int, float]]) -> float:
    """Median evaluations/s over (evaluations, seconds) of each generation."""
    return float(statistics.median(n / s for n, s in generations))


def _local_rate(exp: ExperimentConfig) -> float:
    with LocalEvaluator(exp, 2) as evaluator:
        result = evolve(exp, evaluator)
    return _rate([(h.evaluations, h.seconds) for h in result.history[1:]])


def _service(workers: int, body: Any) -> Any:
    from services.coordinator import Coordinator
    from services.store import open_store
    from workers import start_worker_processes

    with tempfile.TemporaryDirectory() as tmp:
        endpoint = f"tcp/127.0.0.1:{_port()}"
        coordinator = Coordinator(open_store(Path(tmp) / "bench.db"), listen=endpoint)
        coordinator.start()
        procs = start_worker_processes(endpoint, workers, log_level="WARNING")
        try:
            deadline = time.time() + 300
            while coordinator.worker_processes() < workers and time.time() < deadline:
                time.sleep(0.1)
            return body(coordinator)
        finally:
            for p in procs:
                p.terminate()
            for p in procs:
                p.join(30)
            coordinator.close()


def _service_rate(exp: ExperimentConfig) -> float:
    def body(coordinator: Any) -> float:
        run_id = coordinator.submit(exp)
        coordinator.wait(run_id)
        gens = coordinator.store.list_generations(run_id)
        return _rate([(g.evaluations, g.committed_at - before.committed_at)
                      for before, g in itertools.pairwise(gens)])

    return float(_service(2, body))


def _dispatch_rate(n_items: int = 40_000, per_job: int = 64) -> float:
    from services.coordinator import Job

    def body(coordinator: Any) -> float:
        done = threading.Event()
        left = [n_items]
        lock = threading.Lock()

        def on_done(job: Job, message: ResultMessage) -> None:
            with lock:
                left[0] -= len(message.results)
                if left[0] <= 0:
                    done.set()

        jobs = []
        for start in range(0, n_items, per_job):
            items = [JobItem(index=i, payload={}) for i in range(start, min(n_items,
                                                                         start + per_job))]
            jobs.append(Job(JobMessage(job_id=f"bench.{start}", attempt=1, run_id="bench",
                                       generation=0, experiment="{}", items=items, noop=True),
                            on_done, 60.0))
        t0 = time.perf_counter()
        coordinator.dispatcher.submit(jobs)
        done.wait(300)
        return n_items / (time.perf_counter() - t0)

    return float(_service(2, body))


def bench_service(experiment: str = "g1_stable_corner", generations: int = 12,
                  repeats: int = 5) -> dict[str, Any]:
    """The figures above, as a dict; every run's rate is listed too
    (``*_runs_evals_per_s``)."""
    exp = load_experiment(experiment).model_copy(update={"generations": generations})
    local_runs, service_runs = [], []
    for _ in range(repeats):  # alternated, so that a change of load hits both sides
        local_runs.append(_local_rate(exp))
        service_runs.append(_service_rate(exp))
    local, service = statistics.median(local_runs), statistics.median(service_runs)
    dispatch = _dispatch_rate()
    return {"experiment": exp.name, "population": exp.population, "generations": generations,
            "local_evals_per_s": round(local, 1), "service_evals_per_s": round(service, 1),
            "service_efficiency": round(service / local, 3),
            "service_efficiency_best": round(max(service_runs) / max(local_runs), 3),
            "dispatch_evals_per_s": round(dispatch, 1),
            "local_runs_evals_per_s": [round(r, 1) for r in local_runs],
            "service_runs_evals_per_s": [round(r, 1) for r in service_runs]}
