"""One run's evolutionary loop inside the coordinator.

ask → cut into jobs → dispatch → collect → tell → commit the generation in one
transaction → repeat. The loop starts from the run's last committed engine
state, so a restarted coordinator continues exactly where the committed
history ends (evaluations of an uncommitted generation are simply redone,
with the same seeds, hence the same numbers). Every store call goes through a
:class:`StoreRetry`: a store fault pauses the run, it does not fail it.
"""

from __future__ import annotations

import collections
import dataclasses
import logging
import math
import threading
import time
import uuid
import zlib
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, TypeVar

import numpy as np

from common.config import ExperimentConfig
from common.controllers import baseline_record, run_episode, validate
from common.evolution import CachePlan, EvaluationCache, Method, generation_stats, method_of
from common.wire import ItemResult, JobItem, JobMessage
from services.coordinator._collector import Collector, JobFailedError
from services.coordinator._dispatcher import Dispatcher, Job
from services.coordinator._storefaults import StoreAbandonedError, StoreRetry
from services.coordinator._verify import Verifier
from services.store import (
    GenerationRecord,
    IndividualRecord,
    JobRecord,
    RunStatus,
    Store,
    TrajectoryRecord,
    ValidationRecord,
)

__all__ = ["JobFailedError", "JobSizing", "RunLoop"]

log = logging.getLogger("plumeforge.run")

T = TypeVar("T")
# when stops of different reasons come, the strongest is the run's: a shutdown leaves the
# run "running" (to resume), so it must not undo a pause or a cancel asked for before it
_STOP_RANK = {"": 0, "rewind": 1, "shutdown": 2, "paused": 3, "cancelled": 4}


class JobSizing:
    """How a generation's individuals are cut into jobs: guided self-scheduling.

    Each job takes 1/(2·P) of the individuals not yet cut (P: live worker
    processes), 4..64 of them. The first jobs are big, so a generation costs
    few round trips (17 jobs for 500 individuals on 2 processes, against 24
    of equal size before); the last ones are small, so the workers finish a
    generation within a few episodes of each other.
    """

    def __init__(self, processes: Callable[[], int], share: float = 2.0, smallest: int = 4,
                 largest: int = 64) -> None:
        self.processes = processes
        self.share = share
        self.smallest = smallest
        self.largest = largest

    def __call__(self, n: int) -> list[int]:
        """Job sizes, in dispatch order, for `n` individuals (they sum to `n`)."""
        per = self.share * max(1, self.processes())
        sizes, left = [], n
        while left > 0:
            size = min(left, max(self.smallest, min(self.largest, math.ceil(left / per))))
            sizes.append(size)
            left -= size
        return sizes


@dataclasses.dataclass
class _Batch:
    """One dispatched generation: its payloads (ask order), jobs and results."""

    generation: int
    payloads: list[dict[str, Any]]
    jobs: list[Job]
    collector: Collector
    t0: float  # unix seconds before the ask
    plan: CachePlan[ItemResult]  # which individuals the jobs evaluate, and the cache's rest

    @property
    def job_ids(self) -> set[str]:
        return {j.job_id for j in self.jobs}

    def records(self, state: str) -> list[JobRecord]:
        return [_job_record(j, state) for j in self.jobs]


class RunLoop(threading.Thread):
    """Drives one run to its end, a pause or a cancel."""

    def __init__(self, run_id: str, exp: ExperimentConfig, store: Store, dispatcher: Dispatcher,
                 sizing: JobSizing, lease_s: float = 120.0,
                 on_event: Callable[[str, dict[str, Any]], None] | None = None,
                 verifier: Verifier | None = None) -> None:
        super().__init__(name=f"run-{run_id}", daemon=True)
        self.run_id = run_id
        self.exp = exp
        self.store = store
        self.dispatcher = dispatcher
        self.sizing = sizing
        self.lease_s = lease_s
        self.on_event = on_event or (lambda kind, data: None)
        self.stop_event = threading.Event()
        self.stop_reason = ""
        self._shutdown = threading.Event()  # the coordinator stops: no store call waits more
        self._retry = StoreRetry({"run_id": run_id}, self.on_event)
        self._job_ids: set[str] = set()
        self._collector: Collector | None = None  # the batch being evaluated
        self._batch: _Batch | None = None  # ... and its jobs
        self._batch_lock = threading.Lock()  # the batch's jobs: the loop and forget_worker
        self.verifier = verifier
        self._best = math.inf  # the run's best fitness told so far
        # worker id -> the first generation told with a result of it taken unchecked: where
        # the run goes back to if that worker is caught lying (_rewind)
        self._unverified_since: dict[str, int] = {}
        self._rewind_to: int | None = None  # asked for by forget_worker, done by run()
        # generation -> how many of its told results each worker handed in (this coordinator's)
        self._told_by: dict[int, collections.Counter[str]] = {}
        self._writer: ThreadPoolExecutor
        self._method: Method  # built by the run's own thread (run())
        self._exp_json = exp.model_dump_json()

    def stop(self, reason: str) -> None:
        """Ask the loop to stop: the generation being evaluated is dropped unless all its
        results are in (a resume evaluates it again); a cancel also withdraws its jobs."""
        if _STOP_RANK[reason] > _STOP_RANK[self.stop_reason]:
            self.stop_reason = reason
        if reason == "shutdown":
            self._shutdown.set()
        self.stop_event.set()
        if reason == "cancelled":
            self.dispatcher.cancel(set(self._job_ids))
        collector = self._collector
        if collector is not None:
            collector.wake()

    # -- the loop -------------------------------------------------------------------
    def run(self) -> None:
        try:
            self._drop_unfinished_jobs(self.stop_event)  # a crashed or paused generation's
            while True:
                try:
                    self._run()
                except StoreAbandonedError:  # stopped while waiting out a store fault
                    if self.stop_reason != "rewind":
                        self._stopped()
                target, go_on = self._take_rewind()
                if target is None:
                    break
                self._rewind(target)  # even when a cancel, pause or shutdown came too
                if not go_on:  # ... whose status is written already
                    break
        except StoreAbandonedError as exc:  # ... and the coordinator stops: as after a crash
            log.warning("run %s: status not written: %s", self.run_id, exc)
        except Exception as exc:
            log.exception("run %s failed", self.run_id)
            self._failed(f"{type(exc).__name__}: {exc}")
        finally:  # every commit is written by now: drop the rows of what was not finished
            self._drop_unfinished_jobs(self._shutdown)

    def _store(self, what: str, call: Callable[..., T], *args: Any,
               landed: Callable[[], bool] | None = None) -> T:
        """`call(*args)` on the store, waiting out its faults until the run stops (then
        StoreAbandonedError: what the run has not committed, a resume evaluates again)."""
        return self._retry(what, lambda: call(*args), until=self.stop_event, landed=landed)

    def _store_final(self, what: str, call: Callable[..., T], *args: Any) -> T:
        """`call(*args)` on the store, waiting out its faults until the coordinator stops:
        the writes of a stopping run (its status), which no stop may skip."""
        return self._retry(what, lambda: call(*args), until=self._shutdown)

    def _drop_unfinished_jobs(self, until: threading.Event) -> None:
        try:
            self._retry("job rows", lambda: self.store.drop_unfinished_jobs(self.run_id),
                        until=until)
        except Exception:  # observability rows only: never fail a run over them
            log.exception("dropping the unfinished job rows of run %s failed", self.run_id)

    def _failed(self, message: str) -> None:
        try:
            self._store_final("status", self.store.set_run_status, self.run_id, "failed",
                              message)
        except Exception:
            log.exception("run %s: its failure not written", self.run_id)
            return
        self.on_event("run_status", {"run_id": self.run_id, "status": "failed"})

    def _run(self) -> None:
        # built by the run's thread: an engine the experiment cannot make fails the run
        engine = self._method = method_of(self.exp)
        self._cache: EvaluationCache[ItemResult] = EvaluationCache(engine.cache_key)
        assert engine.scenario is not None  # the replay's scenario reads the YAML: once, here
        record = self._store("run", self.store.get_run, self.run_id)
        state = engine.loads(record.engine_state) if record.engine_state else engine.init()
        generation = record.generations_done
        self._best = min([math.inf, *(g.best_fitness for g in
                                      self._store("generations", self.store.list_generations,
                                                  self.run_id)
                                      if not math.isnan(g.best_fitness))])
        self._store("status", self.store.set_run_status, self.run_id, "running")
        self.on_event("run_status", {"run_id": self.run_id, "status": "running"})
        # Between generations the workers wait for tell, ask and the dispatch only:
        # generation g + 1 is dispatched first, then a second thread commits g
        # (statistics, trajectory, engine state, one transaction) while g + 1 is
        # evaluated. Safe for resume: commits run one at a time and in order, so g + 1
        # is never committed before g, and a crash before g's commit lands just means
        # g is evaluated again, with the same seeds and so the same numbers.
        with ThreadPoolExecutor(1, thread_name_prefix=f"commit-{self.run_id}") as committer:
            self._writer = committer
            pending: Future[None] | None = None
            batch = self._next_batch(engine, state, generation)
            if batch is not None:  # later batches' job rows go with the previous commit
                committer.submit(self._store, "job rows", self.store.upsert_jobs,
                                 batch.records("queued"))
                # load the replay's kernels while the workers work
                committer.submit(best_trajectory, self._method, self.run_id, generation,
                                 batch.payloads[0])
            try:
                while batch is not None:
                    results = self._collect(batch)
                    if results is None:  # stopped while evaluating: nothing of it is kept
                        break
                    self._told(batch)
                    fitness = np.array([results[i].fitness for i in range(len(batch.payloads))])
                    state = engine.tell(state, fitness)
                    self._best = min(self._best, float(np.nanmin(fitness, initial=math.inf)))
                    done, seconds = batch, time.time() - batch.t0
                    generation += 1
                    batch = self._next_batch(engine, state, generation)
                    if pending is not None:
                        pending.result()  # commits stay in order, one at a time
                    pending = committer.submit(self._commit, engine, state, done, results,
                                               seconds, batch)
            finally:
                if batch is not None:  # a failed commit or a stop: drop what is in flight
                    with self._batch_lock:
                        job_ids = batch.job_ids
                    self.dispatcher.cancel(job_ids)
            if pending is not None:
                pending.result()
        if generation < self.exp.generations:
            if self.stop_reason != "rewind":
                self._stopped()
            return
        self._finish(engine, state)

    def _next_batch(self, engine: Method, state: Any, generation: int) -> _Batch | None:
        """Ask for generation `generation` and dispatch it (None: the run ends or stops)."""
        if generation >= self.exp.generations or self.stop_event.is_set():
            return None
        t0 = time.time()
        batch = self._jobs(engine.ask(state), generation, t0)
        with self._batch_lock:
            self._job_ids, self._collector, self._batch = batch.job_ids, batch.collector, batch
        self.dispatcher.submit(batch.jobs)
        return batch

    def forget_worker(self, worker_id: str) -> int:
        """`worker_id` was caught lying (services/coordinator/_verify.py): none of its
        unchecked results may stay in the run. When the open generation holds them all,
        they are evaluated again, elsewhere; when a generation already told does, the run
        goes back to the first such generation (a rewind, done by the run's thread). How
        many of its results the run drops either way."""
        with self._batch_lock:
            batch = self._batch
            since = self._unverified_since.get(worker_id)
            if (since is None and batch is not None and batch.collector.closed
                    and worker_id in batch.collector.unverified()):
                since = batch.generation  # complete, and being told
            if since is not None:
                self._ask_rewind(since, worker_id)
                told = sum(n[worker_id] for g, n in self._told_by.items() if g >= since)
                open_ = 0 if batch is None or batch.generation in self._told_by else sum(
                    w == worker_id for w in batch.collector.workers.values())
                return told + open_
            if batch is None or self.stop_event.is_set():
                return 0
            indices = batch.collector.drop_worker(worker_id)
            if not indices:
                return 0
            jobs = self._make_jobs(batch.payloads, indices, batch.generation, batch.collector)
            batch.jobs.extend(jobs)
            self._job_ids = batch.job_ids
        self.dispatcher.submit(jobs)
        log.warning("run %s: %d result(s) of worker %s in generation %d evaluated again",
                    self.run_id, len(indices), worker_id, batch.generation)
        return len(indices)

    def _told(self, batch: _Batch) -> None:
        """Remember which workers' unchecked results generation `batch` tells, and how many
        results of each it holds."""
        with self._batch_lock:
            for worker_id in batch.collector.unverified():
                self._unverified_since.setdefault(worker_id, batch.generation)
            self._told_by[batch.generation] = collections.Counter(
                batch.collector.workers.values())

    def _ask_rewind(self, generation: int, worker_id: str) -> None:
        """Stop the loop so that run() takes the run back to `generation` (batch lock held)."""
        first = self._rewind_to is None
        self._rewind_to = generation if first else min(generation, self._rewind_to or 0)
        log.warning("run %s: worker %s, caught lying, has unchecked results from generation "
                    "%d on: the run goes back to it", self.run_id, worker_id, generation)
        if not self.stop_event.is_set():  # a cancel, pause or shutdown keeps its reason
            self.stop_reason = "rewind"
            self.stop_event.set()
        if self._collector is not None:
            self._collector.wake()

    def _take_rewind(self) -> tuple[int | None, bool]:
        """The generation to go back to, if one was asked for, and whether the loop goes on
        after it (the rewind was the only stop: then the stop is cleared)."""
        with self._batch_lock:
            target, self._rewind_to = self._rewind_to, None
            self._batch = self._collector = None
            go_on = target is not None and self.stop_reason == "rewind"
            if go_on:
                self.stop_event.clear()
                self.stop_reason = ""
            return target, go_on

    def _rewind(self, generation: int) -> None:
        """Take the stored run back to before `generation`: the engine's state rebuilt by
        telling the stored fitness of generations 0..generation−1 again (ask and tell
        are deterministic), the generations from `generation` on deleted. The loop then
        goes on from there as a resumed run does, and ends as an honest run would."""
        engine = self._method
        state = engine.init()
        for g in range(generation):
            payloads = engine.ask(state)
            stored = self._store_final("individuals", self.store.list_individuals,
                                       self.run_id, g)
            if [i.payload for i in stored] != payloads:
                raise RuntimeError(f"generation {g} of run {self.run_id} does not replay: "
                                   "its stored individuals are not the engine's")
            state = engine.tell(state, np.array([i.fitness for i in stored]))
        dropped = self._store_final("rewind", self.store.rewind_run, self.run_id, generation,
                                    engine.dumps(state))
        with self._batch_lock:
            self._unverified_since = {w: g for w, g in self._unverified_since.items()
                                      if g < generation}
            self._told_by = {g: n for g, n in self._told_by.items() if g < generation}
        log.warning("run %s went back to generation %d (%d generation(s) discarded)",
                    self.run_id, generation, dropped)
        self.on_event("run_rewound", {"run_id": self.run_id, "generation": generation,
                                      "discarded": dropped})

    def _jobs(self, payloads: list[dict[str, Any]], generation: int, t0: float) -> _Batch:
        plan = self._cache.plan(payloads)  # what the evaluation cache does not answer
        collector = Collector(len(plan.evaluate), self.verifier, self._best)
        jobs = self._make_jobs(payloads, plan.evaluate, generation, collector)
        return _Batch(generation, payloads, jobs, collector, t0, plan)

    def _make_jobs(self, payloads: list[dict[str, Any]], indices: list[int], generation: int,
                   collector: Collector) -> list[Job]:
        """Jobs evaluating individuals `indices` of `payloads`, their results to `collector`."""
        sizes = self.sizing(len(indices))
        # interleaved, not contiguous: the ask order groups offspring, random and
        # elitist immigrants, whose costs differ; each job takes a run of this order
        n_jobs = len(sizes)
        order = [indices[i] for start in range(n_jobs)
                 for i in range(start, len(indices), n_jobs)]
        jobs, at = [], 0
        for k, size in enumerate(sizes):
            items = [JobItem(index=i, payload=payloads[i]) for i in order[at:at + size]]
            at += size
            message = JobMessage(job_id=f"{self.run_id}.{generation}.{k}."
                                 f"{uuid.uuid4().hex[:6]}", attempt=1, run_id=self.run_id,
                                 generation=generation, experiment=self._exp_json, items=items)
            jobs.append(Job(message, collector.add, self.lease_s, self._method.fitness_range(),
                            collector.fail, outcome_error=self._method.outcome_error))
        return jobs

    def _collect(self, batch: _Batch) -> dict[int, ItemResult] | None:
        """Wait for every index of the batch (None: stopped before it was complete)."""
        try:
            complete = batch.collector.wait(self.stop_event)
        finally:
            with self._batch_lock:  # forget_worker may have added jobs
                job_ids = batch.job_ids
            self.dispatcher.cancel(job_ids)
        return batch.plan.complete(batch.collector.results) if complete else None

    def _commit(self, engine: Method, state: Any, batch: _Batch,
                results: dict[int, ItemResult], seconds: float, queued: _Batch | None) -> None:
        """Commit a finished generation (commit thread), with its job rows and the next
        generation's."""
        generation, payloads = batch.generation, batch.payloads
        stats = generation_stats(engine, state, generation, len(payloads), seconds,
                                 batch.plan.hits)
        individuals = [IndividualRecord(self.run_id, generation, i, payloads[i],
                                        results[i].fitness, list(results[i].metrics))
                       for i in range(len(payloads))]
        best, _ = engine.best(state)
        trajectories = [best_trajectory(self._method, self.run_id, generation, best)]
        record = GenerationRecord(self.run_id, generation, stats.best_fitness,
                                  stats.mean_fitness, stats.median_fitness, stats.mean_size,
                                  stats.best_size, stats.evaluations, seconds, time.time(),
                                  {"diversity": stats.diversity,
                                   "cache_hits": stats.cache_hits})
        jobs = batch.records("done") + (queued.records("queued") if queued is not None else [])
        self._store(f"commit of generation {generation}", self.store.commit_generation, record,
                    individuals, engine.dumps(state), trajectories, jobs,
                    landed=lambda: self._committed(generation))
        # the event carries the stored row, so a live client and GET .../generations agree
        self.on_event("generation", dataclasses.asdict(record))

    def _committed(self, generation: int) -> bool:
        """Whether generation `generation`'s commit landed (its answer lost with a fault)."""
        return self.store.get_run(self.run_id, with_state=False).generations_done > generation

    def _stopped(self) -> None:
        if self.stop_reason == "shutdown":  # the coordinator stops: the run stays "running"
            return  # and the next coordinator resumes it, as after a crash
        status: RunStatus = "cancelled" if self.stop_reason == "cancelled" else "paused"
        self._store_final("status", self.store.set_run_status, self.run_id, status)
        self.on_event("run_status", {"run_id": self.run_id, "status": status})

    def _finish(self, engine: Method, state: Any) -> None:
        best, _ = engine.best(state)
        generation = engine.generation(state) - 1
        summary, trajectories = validate_best(self._method, self.run_id, generation, best)
        self._store("validation", self.store.add_validation,
                    ValidationRecord(self.run_id, generation, summary, time.time()))
        self._store("trajectories", self.store.add_trajectories, trajectories)
        self._store("status", self.store.set_run_status, self.run_id, "finished")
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


def best_trajectory(method: Method, run_id: str, generation: int,
                    payload: dict[str, Any]) -> TrajectoryRecord:
    """The generation's best individual replayed on its first evaluation, recorded (with
    per-trial start poses, exactly its evaluation 0; per evaluation, individual 0's)."""
    from common.sim import cached_instance, episode_start

    exp, scenario = method.exp, method.scenario
    env = scenario.environment
    instance_seed = exp.seed % scenario.instance_pool
    instance = cached_instance(env, instance_seed)
    poses, seed = episode_start(env, scenario.start, 0, scenario.robots,
                                scenario.evaluation_seed(exp.seed, generation, 0, 0),
                                instance.world)
    res = run_episode(method.controller(payload), instance, poses, seed, record=True)
    assert res.trajectory is not None
    return _trajectory_record(run_id, generation, "best", 0, res.trajectory, {
        "environment": env.name, "instance_seed": instance_seed, "start": scenario.start,
        "success": res.success_all, "steps": res.steps_run})


def validate_best(method: Method, run_id: str, generation: int,
                  payload: dict[str, Any]) -> tuple[dict[str, Any], list[TrajectoryRecord]]:
    """Validation of the final best on the scenario's instances, with trajectories, and the
    random walk's on the same instances beside it (its baseline)."""
    n = method.exp.validation_instances
    result = validate(method.controller(payload), method.scenario, n, keep_trajectories=True)
    summary = {**result.record(), "baseline": baseline_record(method.scenario, n)}
    records = [_trajectory_record(run_id, generation, "validation", k, t,
                                  {"instance_seed": k, **result.episodes[k]})
               for k, t in enumerate(result.trajectories or [])]
    return summary, records
