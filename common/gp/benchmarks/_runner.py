"""One benchmark trial: the ask/tell loop with an in-process evaluator."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from common.gp._config import Algorithm, GPConfig
from common.gp._engine import GPEngine
from common.gp._genome import Genome
from common.gp._primitives import PrimitiveSet
from common.gp.benchmarks._ant import AntProblem
from common.gp.benchmarks._regression import REGRESSION_TARGETS, RegressionProblem

__all__ = ["PROBLEMS", "Problem", "TrialResult", "make_problem", "run_trial"]

PROBLEMS = ("santa_fe", "los_altos", *REGRESSION_TARGETS)


class Problem(Protocol):
    """What the runner needs from a benchmark."""

    @property
    def pset(self) -> PrimitiveSet: ...

    def evaluate(self, genomes: Sequence[Genome]) -> npt.NDArray[np.float64]: ...

    def test(self, genome: Genome) -> float | None: ...


@dataclass(frozen=True)
class TrialResult:
    """Outcome of one trial: best train (and test) fitness, final mean size, timing."""

    seed: int
    best_train: float
    best_test: float | None
    mean_final_size: float
    best_size: int
    mean_steps: float
    wall_s: float
    best: Genome


def make_problem(name: str, seed: int) -> Problem:
    """The benchmark ``name`` for a trial seeded ``seed`` (SR data are drawn from it)."""
    if name in ("santa_fe", "los_altos"):
        return AntProblem(name)
    if name in REGRESSION_TARGETS:
        return RegressionProblem(name, seed)
    raise ValueError(f"unknown problem {name!r}; allowed: {list(PROBLEMS)}")


def run_trial(problem_name: str, algorithm: Algorithm, generations: int, population: int,
              seed: int, mutation: str = "chapter3") -> TrialResult:
    """Evolve for ``generations`` generations after the initial population.

    Chapter-3 mutation by default: these are the chapter-3 benchmarks.
    """
    t0 = time.perf_counter()
    problem = make_problem(problem_name, seed)
    config = GPConfig(algorithm=algorithm, population_size=population,
                      mutation="chapter3" if mutation == "chapter3" else "chapter4")
    engine = GPEngine(problem.pset, config)
    state = engine.init(seed)
    steps = []
    for _ in range(generations + 1):
        state = engine.tell(state, problem.evaluate(engine.ask(state)))
        steps.append(state.mean_steps)
    best, best_fit = state.best()
    return TrialResult(seed=seed, best_train=best_fit, best_test=problem.test(best),
                       mean_final_size=state.mean_size(), best_size=len(best),
                       mean_steps=steps[-1],
                       wall_s=time.perf_counter() - t0, best=best)
