"""One run's evolutionary loop inside the coordinator.

ask → cut into jobs → dispatch → collect → tell → commit the generation in one
transaction → repeat. The loop starts from the run's last committed engine
state, so a restarted coordinator continues exactly where the committed
history ends (evaluations of an uncommitted generation are simply redone,
with the same seeds, hence the same numbers).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import threading
import time
import uuid
import zlib
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

import numpy as np

from common.config import ExperimentConfig
from common.evolution import RunEngine, generation_stats
from common.wire import ItemResult, JobItem, JobMessage, ResultMessage
from services.coordinator._dispatcher import Dispatcher, Job
from services.store import (
    GenerationRecord,
    IndividualRecord,
    JobRecord,
    RunStatus,
    Store,
    TrajectoryRecord,
    ValidationRecord,
)

__all__ = ["JobSizing", "RunLoop"]

log = logging.getLogger("plumeforge.run")


class JobSizing:
    """How many individuals go in one job: about 4 jobs per worker process, 4..64 each."""

    def __init__(self, processes: Callable[[], int], per_process: int = 12, smallest: int = 4,
                 largest: int = 64) -> None:
        self.processes = processes
        self.per_process = per_process
        self.smallest = smallest
        self.largest = largest

    def __call__(self, n: int) -> int:
        target = max(1, self.per_process * max(1, self.processes()))
        return max(1, min(n, max(self.smallest, min(self.largest, math.ceil(n / target)))))


class _Collector:
    """Results of one generation, filled from the transport's threads."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.results: dict[int, ItemResult] = {}
        self.cond = threading.Condition()

    def add(self, job: Job, message: ResultMessage) -> None:
        with self.cond:
            for item in message.results:
                self.results.setdefault(item.index, item)
            self.cond.notify_all()

    def wait(self, stop: threading.Event) -> bool:
        with self.cond:
            while len(self.results) < self.n and not stop.is_set():
                self.cond.wait(0.2)
            return len(self.results) == self.n


class RunLoop(threading.Thread):
    """Drives one run to its end, a pause or a cancel."""

    def __init__(self, run_id: str, exp: ExperimentConfig, store: Store, dispatcher: Dispatcher,
                 sizing: JobSizing, lease_s: float = 120.0, noop: bool = False,
                 on_event: Callable[[str, dict[str, Any]], None] | None = None,
                 record_best: bool = True) -> None:
        super().__init__(name=f"run-{run_id}", daemon=True)
        self.run_id = run_id
        self.exp = exp
        self.store = store
        self.dispatcher = dispatcher
        self.sizing = sizing
        self.lease_s = lease_s
        self.noop = noop
        self.record_best = record_best and not noop
        self.on_event = on_event or (lambda kind, data: None)
        self.stop_event = threading.Event()
        self.stop_reason = ""
        self._job_ids: set[str] = set()
        self._writer: ThreadPoolExecutor

    def stop(self, reason: str) -> None:
        """Ask the loop to stop after (pause) or instead of (cancel) this generation."""
        self.stop_reason = reason
        self.stop_event.set()
        if reason == "cancelled":
            self.dispatcher.cancel(set(self._job_ids))

    # -- the loop -------------------------------------------------------------------
    def run(self) -> None:
        try:
            self._run()
        except Exception as exc:
            log.exception("run %s failed", self.run_id)
            self.store.set_run_status(self.run_id, "failed", f"{type(exc).__name__}: {exc}")
            self.on_event("run_status", {"run_id": self.run_id, "status": "failed"})

    def _run(self) -> None:
        engine = RunEngine(self.exp)
        record = self.store.get_run(self.run_id)
        state = engine.loads(record.engine_state) if record.engine_state else engine.init()
        generation = record.generations_done
        self.store.set_run_status(self.run_id, "running")
        self.on_event("run_status", {"run_id": self.run_id, "status": "running"})
        # Generation g is committed by a second thread while generation g + 1 is
        # evaluated: the workers never wait for the database. Safe for resume: a
        # crash before the commit lands just means g is evaluated again, with the
        # same seeds and so the same numbers.
        with ThreadPoolExecutor(1, thread_name_prefix=f"commit-{self.run_id}") as committer:
            self._writer = committer
            pending: Future[None] | None = None
            while generation < self.exp.generations:
                if self.stop_event.is_set():
                    break
                t0 = time.time()
                payloads = engine.ask(state)
                results = self._evaluate(payloads, generation)
                if results is None:  # stopped while evaluating: nothing of it is kept
                    break
                fitness = np.array([results[i].fitness for i in range(len(payloads))])
                state = engine.tell(state, fitness)
                if pending is not None:
                    pending.result()  # commits stay in order, one at a time
                pending = committer.submit(self._commit, engine, state, generation, payloads,
                                           results, time.time() - t0)
                generation += 1
            if pending is not None:
                pending.result()
        if generation < self.exp.generations:
            self._stopped()
            return
        self._finish(engine, state)

    def _evaluate(self, payloads: list[dict[str, Any]],
                  generation: int) -> dict[int, ItemResult] | None:
        collector = _Collector(len(payloads))
        size = self.sizing(len(payloads))
        exp_json = self.exp.model_dump_json()
        jobs = []
        n_jobs = math.ceil(len(payloads) / size)
        for start in range(n_jobs):
            # interleaved, not contiguous: the ask order groups offspring, random and
            # elitist immigrants, whose costs differ, and even jobs finish together
            items = [JobItem(index=i, payload=payloads[i])
                     for i in range(start, len(payloads), n_jobs)]
            message = JobMessage(job_id=f"{self.run_id}.{generation}.{start}."
                                 f"{uuid.uuid4().hex[:6]}", attempt=1, run_id=self.run_id,
                                 generation=generation, experiment=exp_json, items=items,
                                 noop=self.noop)
            jobs.append(Job(message, collector.add, self.lease_s))
        self._job_ids = {j.job_id for j in jobs}
        # job rows are bookkeeping: written by the commit thread, never blocking dispatch
        self._writer.submit(self.store.upsert_jobs, [_job_record(j, "queued") for j in jobs])
        self.dispatcher.submit(jobs)
        complete = collector.wait(self.stop_event)
        self.dispatcher.cancel(self._job_ids)
        if not complete:
            return None
        self._writer.submit(self.store.upsert_jobs, [_job_record(j, "done") for j in jobs])
        return collector.results

    def _commit(self, engine: RunEngine, state: Any, generation: int,
                payloads: list[dict[str, Any]], results: dict[int, ItemResult],
                seconds: float) -> None:
        stats = generation_stats(engine, state, generation, len(payloads), seconds)
        individuals = [IndividualRecord(self.run_id, generation, i, payloads[i],
                                        results[i].fitness, list(results[i].metrics))
                       for i in range(len(payloads))]
        trajectories = []
        if self.record_best:
            population, fitness = engine.population(state)
            trajectories.append(best_trajectory(self.exp, self.run_id, generation,
                                                population[int(np.argmin(fitness))]))
        record = GenerationRecord(self.run_id, generation, stats.best_fitness,
                                  stats.mean_fitness, stats.median_fitness, stats.mean_size,
                                  stats.best_size, stats.evaluations, seconds, time.time(),
                                  {"diversity": stats.diversity})
        self.store.commit_generation(record, individuals, engine.dumps(state), trajectories)
        # the event carries the stored row, so a live client and GET .../generations agree
        self.on_event("generation", dataclasses.asdict(record))

    def _stopped(self) -> None:
        if self.stop_reason == "shutdown":  # the coordinator stops: the run stays "running"
            return  # and the next coordinator resumes it, as after a crash
        status: RunStatus = "cancelled" if self.stop_reason == "cancelled" else "paused"
        self.store.set_run_status(self.run_id, status)
        self.on_event("run_status", {"run_id": self.run_id, "status": status})

    def _finish(self, engine: RunEngine, state: Any) -> None:
        if not self.noop:
            payloads, f = engine.population(state)
            summary, trajectories = validate_best(self.exp, self.run_id,
                                                  engine.generation(state) - 1,
                                                  payloads[int(np.argmin(f))])
            self.store.add_validation(ValidationRecord(self.run_id, engine.generation(state) - 1,
                                                       summary, time.time()))
            self.store.add_trajectories(trajectories)
        self.store.set_run_status(self.run_id, "finished")
        self.on_event("run_status", {"run_id": self.run_id, "status": "finished"})


def _job_record(job: Job, state: str) -> JobRecord:
    m = job.message
    return JobRecord(m.job_id, m.run_id, m.generation, m.attempt, state,  # type: ignore[arg-type]
                     job.worker_id, job.deadline or None, [it.index for it in m.items],
                     time.time())


def _trajectory_record(run_id: str, generation: int, kind: str, index: int, traj: np.ndarray,
                       meta: dict[str, Any]) -> TrajectoryRecord:
    data = zlib.compress(np.ascontiguousarray(traj, dtype=np.float32).tobytes(), 6)
    return TrajectoryRecord(run_id, generation, kind, index, data,  # type: ignore[arg-type]
                            tuple(int(s) for s in traj.shape), meta)  # type: ignore[arg-type]


def best_trajectory(exp: ExperimentConfig, run_id: str, generation: int,
                    payload: dict[str, Any]) -> TrajectoryRecord:
    """The generation's best individual replayed on its first evaluation, recorded."""
    from common.controllers._episode import run_episode
    from common.evolution import scenario_of
    from common.evolution._runs import controller_of
    from common.sim import cached_instance, derive_seed, start_poses

    scenario = scenario_of(exp)
    env = scenario.environment
    instance_seed = exp.seed % scenario.instance_pool
    rng = np.random.default_rng([exp.seed, generation, 0, 0])
    poses = start_poses(env, scenario.start, 0, scenario.robots, rng)
    res = run_episode(controller_of(exp, payload), cached_instance(env, instance_seed), poses,
                      derive_seed(exp.seed, generation, 0, 0), record=True)
    assert res.trajectory is not None
    return _trajectory_record(run_id, generation, "best", 0, res.trajectory, {
        "environment": env.name, "instance_seed": instance_seed, "start": scenario.start,
        "success": res.success_all, "steps": res.steps_run})


def validate_best(exp: ExperimentConfig, run_id: str, generation: int,
                  payload: dict[str, Any]) -> tuple[dict[str, Any], list[TrajectoryRecord]]:
    """Validation of the final best on the scenario's instances, with trajectories."""
    from common.controllers._evaluation import validate
    from common.evolution import scenario_of
    from common.evolution._runs import controller_of

    result = validate(controller_of(exp, payload), scenario_of(exp), exp.validation_instances,
                      keep_trajectories=True)
    summary = {**result.summary(), "durations_s": result.durations_s,
               "episodes": result.episodes}
    records = [_trajectory_record(run_id, generation, "validation", k, t,
                                  {"instance_seed": k, **result.episodes[k]})
               for k, t in enumerate(result.trajectories or [])]
    return summary, records
