"""Evolution with a local evaluator: in-process or a spawn process pool.

The loop is ask → evaluate → tell, `experiment.generations` times, through
:class:`Method`. An individual's evaluation seeds come from (run seed,
generation, index in the ask list, evaluation), never from the process
that runs it, so the result is the same for any number of processes.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from common.config import ExperimentConfig
from common.controllers import EvaluationOutcome
from common.evolution._cache import EvaluationCache
from common.evolution._methods import Method, evaluate_payload, method_of
from common.evolution._payloads import payload_sha256

__all__ = ["EvolutionResult", "GenerationStats", "LocalEvaluator", "evaluate_items", "evolve",
           "population_sha256"]

Payload = dict[str, Any]


def evaluate_items(exp_json: str, generation: int,
                   items: list[tuple[int, Payload]]) -> list[EvaluationOutcome]:
    """Evaluate (index, payload) pairs of one generation, in order; runs in a pool process
    (this module's LocalEvaluator, plumeforge.local's PoolWorker) or in-process."""
    return [evaluate_payload(exp_json, generation, index, payload) for index, payload in items]


def _warm(exp_json: str) -> None:
    """Compile / load the numba kernels and the training instance in a new worker."""
    exp = ExperimentConfig.model_validate_json(exp_json)
    engine = method_of(exp)
    payload = engine.ask(engine.init())[0]
    evaluate_payload(exp_json, 0, 0, payload)


class LocalEvaluator:
    """Evaluates payloads of one experiment in this process or a spawn process pool."""

    def __init__(self, exp: ExperimentConfig, processes: int | None = None) -> None:
        self.exp_json = exp.model_dump_json()
        self.processes = max(1, processes or os.cpu_count() or 1)
        self._pool: ProcessPoolExecutor | None = None
        if self.processes > 1:
            self._pool = ProcessPoolExecutor(
                self.processes, mp_context=multiprocessing.get_context("spawn"),
                initializer=_warm, initargs=(self.exp_json,))

    def __enter__(self) -> LocalEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None

    def __call__(self, payloads: Sequence[Payload], generation: int) -> np.ndarray:
        items = list(enumerate(payloads))
        fitness = np.empty(len(items))
        if self._pool is None:
            chunks = [items]
            results = [evaluate_items(self.exp_json, generation, items)]
        else:
            n_chunks = 4 * self.processes
            chunks = [items[k::n_chunks] for k in range(n_chunks) if items[k::n_chunks]]
            futures = [self._pool.submit(evaluate_items, self.exp_json, generation, c)
                       for c in chunks]
            results = [f.result() for f in futures]
        for chunk, outcomes in zip(chunks, results, strict=True):
            for (index, _), outcome in zip(chunk, outcomes, strict=True):
                fitness[index] = outcome.fitness
        return fitness


@dataclass(frozen=True)
class GenerationStats:
    """Statistics of one generation's population after survival."""

    generation: int
    best_fitness: float
    mean_fitness: float
    median_fitness: float
    mean_size: float
    best_size: int
    evaluations: int
    seconds: float
    diversity: float  # distinct genotypes / population size (1: all different)
    cache_hits: int = 0  # of the evaluations, those the evaluation cache answered

    @property
    def cache_hit_rate(self) -> float:
        return self.cache_hits / self.evaluations if self.evaluations else 0.0

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def generation_stats(engine: Method, state: Any, generation: int, evaluations: int,
                     seconds: float, cache_hits: int = 0) -> GenerationStats:
    """Statistics of the population held by `state` after a tell.

    Read from the state itself (no payloads built): the coordinator computes
    them after every generation, on CPU its workers share.
    """
    f = engine.fitness(state)
    sizes = engine.sizes(state)
    best = int(np.argmin(f))
    distinct = len(set(engine.genotype_keys(state))) / len(f)  # = distinct payload reprs
    return GenerationStats(generation, float(f[best]), float(np.mean(f)), float(np.median(f)),
                           float(sizes.mean()), int(sizes[best]), evaluations, seconds, distinct,
                           cache_hits)


def population_sha256(engine: Method, state: Any) -> str:
    """Hash of the whole population and its fitness (the run's fingerprint)."""
    payloads, f = engine.population(state)
    return payload_sha256({"population": payloads, "fitness": [float(v) for v in f]})


@dataclass
class EvolutionResult:
    """The final state, the best individual and the per-generation history."""

    engine: Method
    state: Any
    best: Payload
    best_fitness: float
    history: list[GenerationStats] = field(default_factory=list)


def evolve(exp: ExperimentConfig, evaluator: Callable[[Sequence[Payload], int], np.ndarray],
           on_generation: Callable[[GenerationStats], None] | None = None) -> EvolutionResult:
    """Run `exp.generations` ask/evaluate/tell rounds from `exp.seed`.

    With the evaluation cache on (per-trial poses), `evaluator` gets only the
    individuals the cache does not answer; their evaluations then do not depend on
    their index in the ask list, so the position in what it gets serves as one.
    """
    engine = method_of(exp)
    state = engine.init()
    cache: EvaluationCache[float] = EvaluationCache(engine.cache_key)
    history = []
    for generation in range(exp.generations):
        t0 = time.perf_counter()
        payloads = engine.ask(state)
        plan = cache.plan(payloads)
        todo = [payloads[i] for i in plan.evaluate]
        values = evaluator(todo, generation) if todo else np.zeros(0)
        done = plan.complete(dict(zip(plan.evaluate, (float(v) for v in values), strict=True)))
        fitness = np.array([done[i] for i in range(len(payloads))])
        state = engine.tell(state, fitness)
        stats = generation_stats(engine, state, generation, len(payloads),
                                 time.perf_counter() - t0, plan.hits)
        history.append(stats)
        if on_generation is not None:
            on_generation(stats)
    payloads, f = engine.population(state)
    best = int(np.argmin(f))
    return EvolutionResult(engine, state, payloads[best], float(f[best]), history)
