"""GP evolution with a local evaluator: in-process or a spawn process pool.

The loop is ask → evaluate → tell, `experiment.generations` times. An
individual's evaluation seeds come from (run seed, generation, index in the
ask list, evaluation), never from the process that runs it, so the result is
the same for any number of processes.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from common.config import ExperimentConfig, load_environment
from common.controllers._compile import compile_controller
from common.controllers._evaluation import Scenario, evaluate
from common.gp import (
    Genome,
    GPConfig,
    GPEngine,
    GPState,
    PrimitiveSet,
    genome_to_json,
    osl_primitives,
)

__all__ = ["EvolutionResult", "GenerationStats", "LocalEvaluator", "evolve", "genome_sha256",
           "scenario_of"]


def primitive_set_of(exp: ExperimentConfig) -> PrimitiveSet:
    """The OSL primitive set an experiment evolves with."""
    return osl_primitives(team=exp.primitives == "osl_team")


def scenario_of(exp: ExperimentConfig) -> Scenario:
    """The scenario (environment, start, robots, fitness) of an experiment."""
    return Scenario(load_environment(exp.environment), exp.start, exp.robots, exp.fitness,
                    exp.evaluations, exp.instance_pool)


def gp_config_of(exp: ExperimentConfig) -> GPConfig:
    """Engine parameters of an experiment (thesis Table 4.2 unless overridden)."""
    return GPConfig(algorithm=exp.algorithm, population_size=exp.population,
                    crossover_rate=exp.crossover_rate, mutation_rate=exp.mutation_rate,
                    elite_size=exp.elite_size, init_max_depth=exp.init_max_depth,
                    mutation=exp.mutation)


def genome_sha256(pset: PrimitiveSet, genome: Genome) -> str:
    """Hash of the genome's canonical JSON: equal hashes, equal controllers."""
    text = json.dumps(genome_to_json(pset, genome), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


@lru_cache(maxsize=8)
def _worker_context(exp_json: str) -> tuple[PrimitiveSet, Scenario, int]:
    exp = ExperimentConfig.model_validate_json(exp_json)
    return primitive_set_of(exp), scenario_of(exp), exp.seed


def _evaluate_chunk(exp_json: str, generation: int,
                    chunk: list[tuple[int, bytes, bytes, int]]) -> list[tuple[int, float]]:
    """Evaluate (index, sym bytes, par bytes, n_nodes) genomes; runs in a worker process."""
    pset, scenario, seed = _worker_context(exp_json)
    out = []
    for index, sym, par, n in chunk:
        genome = Genome(np.frombuffer(sym, dtype=np.int32),
                        np.frombuffer(par, dtype=np.float64).reshape(n, pset.n_columns))
        ctl = compile_controller(pset, genome)
        out.append((index, evaluate(ctl, scenario, seed, generation, index).fitness))
    return out


def _warm(exp_json: str) -> None:
    """Compile / load the numba kernels and the training instance in a new worker."""
    pset, scenario, seed = _worker_context(exp_json)
    from common.gp import ramped_half_and_half

    g = ramped_half_and_half(pset, np.random.default_rng(0), 1)[0]
    evaluate(compile_controller(pset, g), scenario, seed, 0, 0)


class LocalEvaluator:
    """Evaluates genomes of one experiment in this process or a spawn process pool."""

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

    def __call__(self, genomes: Sequence[Genome], generation: int) -> np.ndarray:
        items = [(i, g.sym.tobytes(), g.par.tobytes(), len(g)) for i, g in enumerate(genomes)]
        fitness = np.empty(len(items))
        if self._pool is None:
            results = _evaluate_chunk(self.exp_json, generation, items)
        else:
            n_chunks = 4 * self.processes
            chunks = [items[k::n_chunks] for k in range(n_chunks) if items[k::n_chunks]]
            futures = [self._pool.submit(_evaluate_chunk, self.exp_json, generation, c)
                       for c in chunks]
            results = [r for f in futures for r in f.result()]
        for index, value in results:
            fitness[index] = value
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

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class EvolutionResult:
    """The final state, the best individual and the per-generation history."""

    pset: PrimitiveSet
    state: GPState
    best: Genome
    best_fitness: float
    history: list[GenerationStats] = field(default_factory=list)


def evolve(exp: ExperimentConfig, evaluator: Callable[[Sequence[Genome], int], np.ndarray],
           on_generation: Callable[[GenerationStats], None] | None = None) -> EvolutionResult:
    """Run `exp.generations` ask/evaluate/tell rounds from `exp.seed`."""
    pset = primitive_set_of(exp)
    engine = GPEngine(pset, gp_config_of(exp))
    state = engine.init(exp.seed)
    history = []
    for generation in range(exp.generations):
        t0 = time.perf_counter()
        genomes = engine.ask(state)
        fitness = evaluator(genomes, generation)
        state = engine.tell(state, fitness)
        sizes = np.array([len(g) for g in state.population])
        f = state.fitness
        best = int(np.argmin(f))
        stats = GenerationStats(generation, float(f[best]), float(np.mean(f)),
                                float(np.median(f)), float(sizes.mean()), int(sizes[best]),
                                len(genomes), time.perf_counter() - t0)
        history.append(stats)
        if on_generation is not None:
            on_generation(stats)
    best = int(np.argmin(state.fitness))
    return EvolutionResult(pset, state, state.population[best], float(state.fitness[best]),
                           history)
