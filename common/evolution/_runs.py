"""One facade over the evolution engines, for the local loop and the coordinator.

A run is an experiment plus its engine state. The coordinator and the local
loop only ever call :class:`RunEngine` and :func:`evaluate_payload`:
- `ask` gives JSON-ready *payloads*, one per individual to evaluate;
- a worker turns a payload back into a controller with `evaluate_payload`,
  seeded by (run seed, generation, index) alone;
- `tell` takes the fitness values in ask order;
- `dumps`/`loads` persist the whole state (generator included) as bytes.

So a run gives the same numbers whoever evaluates it.
"""

from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from typing import Any

import numpy as np

from common.config import ExperimentConfig, load_environment
from common.controllers._compile import compile_controller
from common.controllers._evaluation import EvaluationOutcome, Scenario, evaluate
from common.gp import (
    Genome,
    GPConfig,
    GPEngine,
    GPState,
    PrimitiveSet,
    osl_primitives,
    render,
    state_from_bytes,
    state_to_bytes,
    validate,
)

__all__ = [
    "RunEngine",
    "evaluate_payload",
    "genome_of_payload",
    "payload_of_genome",
    "payload_sha256",
    "primitive_set_of",
    "scenario_of",
]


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


def payload_of_genome(genome: Genome) -> dict[str, Any]:
    """Compact JSON form: symbol ids and the parameter matrix (None for unused cells)."""
    par = [[None if np.isnan(v) else float(v) for v in row] for row in genome.par]
    return {"sym": [int(s) for s in genome.sym], "par": par}


def genome_of_payload(pset: PrimitiveSet, payload: dict[str, Any]) -> Genome:
    """Inverse of :func:`payload_of_genome`; raises GenomeError/ValueError when malformed."""
    sym = np.asarray(payload["sym"], dtype=np.int32)
    par = np.array([[np.nan if v is None else v for v in row] for row in payload["par"]],
                   dtype=np.float64).reshape(len(sym), pset.n_columns)
    genome = Genome(sym, par)
    validate(pset, genome)
    return genome


def payload_sha256(payload: dict[str, Any]) -> str:
    """Hash of a payload's canonical JSON: equal hashes, equal individuals."""
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


@lru_cache(maxsize=16)
def _context(exp_json: str) -> tuple[ExperimentConfig, PrimitiveSet, Scenario]:
    exp = ExperimentConfig.model_validate_json(exp_json)
    return exp, primitive_set_of(exp), scenario_of(exp)


def evaluate_payload(exp_json: str, generation: int, index: int,
                     payload: dict[str, Any]) -> EvaluationOutcome:
    """Fitness and per-evaluation metrics of individual `index` of `generation`."""
    exp, pset, scenario = _context(exp_json)
    ctl = compile_controller(pset, genome_of_payload(pset, payload))
    return evaluate(ctl, scenario, exp.seed, generation, index)


class RunEngine:
    """The engine of one experiment behind a payload/bytes interface."""

    def __init__(self, exp: ExperimentConfig) -> None:
        self.exp = exp
        self.exp_json = exp.model_dump_json()
        self.pset = primitive_set_of(exp)
        self.engine = GPEngine(self.pset, gp_config_of(exp))

    def init(self) -> GPState:
        return self.engine.init(self.exp.seed)

    def ask(self, state: GPState) -> list[dict[str, Any]]:
        return [payload_of_genome(g) for g in self.engine.ask(state)]

    def tell(self, state: GPState, fitness: np.ndarray) -> GPState:
        return self.engine.tell(state, fitness)

    def dumps(self, state: GPState) -> bytes:
        return state_to_bytes(self.pset, state)

    def loads(self, data: bytes) -> GPState:
        return state_from_bytes(self.pset, data)

    def generation(self, state: GPState) -> int:
        return int(state.generation)

    def population(self, state: GPState) -> tuple[list[dict[str, Any]], np.ndarray]:
        """The surviving population (after the last tell) and its fitness."""
        return [payload_of_genome(g) for g in state.population], np.asarray(state.fitness)

    def size(self, payload: dict[str, Any]) -> int:
        return len(payload["sym"])

    def describe(self, payload: dict[str, Any]) -> str:
        """The individual as a person reads it (thesis pseudo-code)."""
        return render(self.pset, genome_of_payload(self.pset, payload))
