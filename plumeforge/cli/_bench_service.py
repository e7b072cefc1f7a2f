"""`plumeforge bench service`: what the service costs over in-process evaluation.

- `service_efficiency`: evaluations per second of one experiment through a
  coordinator with 2 local worker processes, divided by the same run's
  evaluations per second with the in-process evaluator using 2 processes,
  on the same 2 cores. Both stacks are started once and kept warm; then
  `rounds` paired rounds each run the experiment once locally and once
  through the service, in alternating order (local first in even rounds,
  service first in odd ones). Generation 0 is excluded; the service side is
  timed from commit to commit, so dispatch, result handling, tell and the
  database commit are all counted. A run's rate is the median of its
  generations' rates (each side timed from one generation's end to the
  next), a round's ratio is service ÷ local, and
  `service_efficiency` is the median of the rounds' ratios.
  Why paired rounds: this shared VM's speed drifts by 30% and more within
  minutes (back-to-back local runs of one seed at 911 and 1,397
  evaluations/s), so a ratio of two sides measured minutes apart mostly
  measures the drift. The two runs of a round are seconds apart.
  `service_efficiency_of_medians` (median service run ÷ median local run)
  is printed for comparison.
  Why 40 rounds (~4.5 minutes): single rounds' ratios range from 0.6 to
  1.3 here. The median of 10 moved by ±0.04 from run to run, the median
  of 20 by ±0.02 (standard deviation 0.019 over 12 runs, sessions 5-6);
  40 rounds bring that to about ±0.013.
- `dispatch_evals_per_s`: no-op evaluations per second through the pull
  queue alone (jobs of 64 individuals, 2 processes of :class:`NoopWorker`, which
  answers fitness 0 without evaluating): the transport's
  capacity.

No figure comes from a crippled stack: :class:`BenchError` is raised when fewer
worker processes than asked have joined within `join_timeout_s`, or when the
no-op jobs are not all answered within `dispatch_timeout_s`.
"""

from __future__ import annotations

import contextlib
import itertools
import statistics
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from common.config import ExperimentConfig, load_experiment
from common.evolution import LocalEvaluator, evolve
from common.wire import ItemResult, JobItem, JobMessage, ResultMessage
from workers import Worker

__all__ = ["BenchError", "NoopWorker", "bench_service", "service_stack"]


class BenchError(RuntimeError):
    """The stack the bench measures is not the one asked for (a worker missing, a
    stalled dispatch): no figure is reported."""


def _port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _rate(generations: list[tuple[int, float]]) -> float:
    """Median evaluations/s over (evaluations, seconds) of each generation."""
    return float(statistics.median(n / s for n, s in generations))


def _local_rate(exp: ExperimentConfig, evaluator: LocalEvaluator) -> float:
    """Timed from one generation's end to the next, as the service is from commit to
    commit (so the statistics computed between generations count on both sides)."""
    ends: list[tuple[int, float]] = []
    evolve(exp, evaluator, lambda h: ends.append((h.evaluations, time.perf_counter())))
    return _rate([(n, t - before) for (_, before), (n, t) in itertools.pairwise(ends)])


def _wait_for_workers(coordinator: Any, workers: int, timeout_s: float) -> None:
    """Return once `workers` worker processes are live on `coordinator`; BenchError
    if fewer have joined after `timeout_s` seconds."""
    deadline = time.monotonic() + timeout_s
    while coordinator.worker_processes() < workers:
        if time.monotonic() >= deadline:
            raise BenchError(f"only {coordinator.worker_processes()} of {workers} worker "
                             f"processes joined within {timeout_s:g} s")
        time.sleep(0.1)


class NoopWorker(Worker):
    """A worker answering fitness 0 without evaluating: the dispatch benchmark's."""

    def evaluate_item(self, job: JobMessage, item: JobItem) -> ItemResult:
        return ItemResult(index=item.index, fitness=0.0)


@contextlib.contextmanager
def service_stack(workers: int, join_timeout_s: float = 300.0,
                  worker: type[Worker] = Worker) -> Iterator[Any]:
    """A coordinator on a temporary SQLite file and `workers` local worker processes
    (running `worker`) connected to it over loopback TCP, all ready; yields the
    coordinator. BenchError if they have not all joined within `join_timeout_s` seconds."""
    from services.coordinator import Coordinator, ZenohTransport
    from services.store import open_store
    from workers import start_worker_processes

    with tempfile.TemporaryDirectory() as tmp:
        endpoint = f"tcp/127.0.0.1:{_port()}"
        coordinator = Coordinator(open_store(Path(tmp) / "bench.db"),
                                  ZenohTransport(listen=endpoint))
        coordinator.start()
        procs = start_worker_processes(endpoint, workers, log_level="WARNING", worker=worker,
                                       warm=worker is Worker)
        try:
            _wait_for_workers(coordinator, workers, join_timeout_s)
            yield coordinator
        finally:
            for p in procs:
                p.terminate()
            for p in procs:
                p.join(30)
            coordinator.close()


def _service_rate(exp: ExperimentConfig, coordinator: Any) -> float:
    run_id = coordinator.submit(exp)
    coordinator.wait(run_id)
    gens = coordinator.store.list_generations(run_id)
    return _rate([(g.evaluations, g.committed_at - before.committed_at)
                  for before, g in itertools.pairwise(gens)])


def _dispatch_rate(coordinator: Any, n_items: int = 40_000, per_job: int = 64,
                  timeout_s: float = 300.0) -> float:
    """No-op evaluations per second through the coordinator's pull queue; BenchError
    if they are not all answered within `timeout_s` seconds (the jobs are then
    cancelled)."""
    from services.coordinator import Job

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
                                   generation=0, experiment="{}", items=items),
                        on_done, 60.0))
    t0 = time.perf_counter()
    coordinator.dispatcher.submit(jobs)
    if not done.wait(timeout_s):
        coordinator.dispatcher.cancel({j.job_id for j in jobs})
        with lock:
            unanswered = left[0]
        raise BenchError(f"dispatch stalled: {unanswered} of {n_items} no-op evaluations "
                         f"unanswered after {timeout_s:g} s")
    return n_items / (time.perf_counter() - t0)


def bench_service(experiment: str = "g1_stable_corner", generations: int = 8,
                  rounds: int = 40, join_timeout_s: float = 300.0,
                  dispatch_timeout_s: float = 300.0) -> dict[str, Any]:
    """The figures above, as a dict; every run's rate and every round's ratio are
    listed too. BenchError (and no figures) if the stack is short of workers or the
    dispatch stalls."""
    exp = load_experiment(experiment).model_copy(update={"generations": generations})
    local_runs, service_runs = [], []
    with LocalEvaluator(exp, 2) as evaluator, service_stack(2, join_timeout_s) as coordinator:
        for r in range(rounds):
            if r % 2 == 0:
                local_runs.append(_local_rate(exp, evaluator))
                service_runs.append(_service_rate(exp, coordinator))
            else:
                service_runs.append(_service_rate(exp, coordinator))
                local_runs.append(_local_rate(exp, evaluator))
    with service_stack(2, join_timeout_s, NoopWorker) as coordinator:
        dispatch = _dispatch_rate(coordinator, timeout_s=dispatch_timeout_s)
    ratios = [s / lo for s, lo in zip(service_runs, local_runs, strict=True)]
    local, service = statistics.median(local_runs), statistics.median(service_runs)
    return {"experiment": exp.name, "population": exp.population, "generations": generations,
            "rounds": rounds,
            "local_evals_per_s": round(local, 1), "service_evals_per_s": round(service, 1),
            "service_efficiency": round(statistics.median(ratios), 3),
            "service_efficiency_of_medians": round(service / local, 3),
            "dispatch_evals_per_s": round(dispatch, 1),
            "round_ratios": [round(x, 3) for x in ratios],
            "local_runs_evals_per_s": [round(x, 1) for x in local_runs],
            "service_runs_evals_per_s": [round(x, 1) for x in service_runs]}
