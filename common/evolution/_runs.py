"""One facade over the evolution engines, for the local loop and the coordinator.

A run is an experiment plus its engine state. The coordinator and the local
loop only ever call :class:`RunEngine` and :func:`evaluate_payload`:
- `ask` gives JSON-ready *payloads*, one per individual to evaluate;
- a worker turns a payload back into a controller with `evaluate_payload`,
  seeded by (run seed, generation, index) alone;
- `tell` takes the fitness values in ask order;
- `dumps`/`loads` persist the whole state (generator included) as bytes.

So a run gives the same numbers whoever evaluates it. Every method of
ExperimentConfig goes through the same facade: ``gp`` and ``gpi`` payloads
are genomes ``{"sym": [...], "params": [...]}``; ``ei`` and ``idb`` payloads
are GA vectors ``{"genes": [df, r, tau]}``. A GPI experiment's Infotaxis
parameters travel inside the experiment JSON (a params_file is read when
the config is validated).
"""

from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from typing import Any

import numpy as np

from common.config import ExperimentConfig, load_environment
from common.controllers import (
    CompiledController,
    EvaluationOutcome,
    Scenario,
    compile_controller,
    evaluate,
    infotaxis_controller,
)
from common.evolution._parameters import format_infotaxis_genes
from common.ga import GAConfig, GAEngine, GAState, ga_state_from_bytes, ga_state_to_bytes
from common.gp import (
    Genome,
    GPConfig,
    GPEngine,
    PrimitiveSet,
    osl_primitives,
    params_matrix,
    render,
    state_from_bytes,
    state_to_bytes,
    validate,
)
from common.infotaxis import PlumeModel, idb_rmse
from common.sim import cached_instance

__all__ = [
    "RunEngine",
    "controller_of",
    "evaluate_payload",
    "fitness_range",
    "ga_config_of",
    "genome_of_payload",
    "is_ga",
    "payload_of_genome",
    "payload_sha256",
    "plume_model_of",
    "primitive_set_of",
    "scenario_of",
]


def is_ga(exp: ExperimentConfig) -> bool:
    """True for the GA methods (EI, IDB), whose payloads are {"genes": [df, r, tau]}."""
    return exp.method in ("ei", "idb")


# F1 sums 2 terms, F2 3 and F3 5, each in [0, 1] (common/controllers/_fitness.py)
_FITNESS_TERMS = {"F1": 2, "F2": 3, "F3": 5}
_ROUNDING = 1e-6  # slack for float sums at the bounds (t/T = 1 when time runs out)


def fitness_range(exp: ExperimentConfig) -> tuple[float, float]:
    """The values an individual's fitness can take: a result outside is refused.

    GP, GPI and EI: the mean over evaluations of F1, F2 or F3, whose terms d/D,
    t/T, t_p/t, u and l each lie in [0, 1]. IDB: an RMSE between two maps of
    probabilities, in [0, 1].
    """
    high = 1.0 if exp.method == "idb" else float(_FITNESS_TERMS[exp.fitness])
    return -_ROUNDING, high + _ROUNDING


def primitive_set_of(exp: ExperimentConfig) -> PrimitiveSet:
    """The OSL primitive set an experiment evolves with (GPI adds Infotaxis())."""
    return osl_primitives(team=exp.primitives == "osl_team", infotaxis=exp.method == "gpi")


def ga_config_of(exp: ExperimentConfig) -> GAConfig:
    """GA parameters of an EI/IDB experiment (thesis 4.3.1 and Table 4.2)."""
    return GAConfig(population_size=exp.population, crossover_rate=exp.crossover_rate,
                    mutation_rate=exp.ga_mutation_rate, elite_size=exp.elite_size)


def plume_model_of(exp: ExperimentConfig, genes: list[float] | None = None) -> PlumeModel:
    """Infotaxis's model: `genes` (df, r, tau) for EI/IDB, else the experiment's own."""
    info = exp.infotaxis
    df, r, tau = genes if genes is not None else (info.df, info.r, info.tau)
    if df is None or r is None or tau is None:
        raise ValueError(f"experiment {exp.name!r} has no Infotaxis parameters")
    env = load_environment(exp.environment)
    return PlumeModel(float(df), float(r), float(tau), info.sensor_radius_m, info.cell_m,
                      exp.update_every_steps, success_radius_m=env.success_radius_m)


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
    """Compact JSON form: the symbol ids, and the values of the parameter cells the
    symbols use, row by row (a valid genome's non-NaN cells; the primitive set says
    which). 16 KB for a job of 64 trees, 3.5x less than a matrix with nulls, and 10x
    faster to decode (docs/service.md)."""
    return {"sym": genome.sym.tolist(), "params": genome.par[~np.isnan(genome.par)].tolist()}


def genome_of_payload(pset: PrimitiveSet, payload: dict[str, Any]) -> Genome:
    """Inverse of :func:`payload_of_genome`; raises GenomeError/ValueError when malformed.

    Also reads the older form ``{"sym": [...], "par": [[...]]}`` (one row per node,
    None for a cell it does not use), which databases written before still hold.
    """
    sym = np.asarray(payload["sym"], dtype=np.int32)
    if "params" not in payload:
        cells = np.array(payload["par"], dtype=object).reshape(len(sym), pset.n_columns)
        cells[cells == None] = np.nan  # noqa: E711 - elementwise test on an object array
        genome = Genome(sym, cells.astype(np.float64))
    else:
        genome = Genome(sym, params_matrix(pset, sym, payload["params"]))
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


def _genes(payload: dict[str, Any]) -> list[float]:
    genes = [float(v) for v in payload["genes"]]
    if len(genes) != 3 or not all(np.isfinite(genes)) or min(genes) <= 0:
        raise ValueError(f"a GA payload needs 3 positive genes (df, r, tau), got {genes}")
    return genes


def evaluate_payload(exp_json: str, generation: int, index: int,
                     payload: dict[str, Any]) -> EvaluationOutcome:
    """Fitness and per-evaluation metrics of individual `index` of `generation`.

    EI: F2 (the experiment's fitness) over its evaluations of an Infotaxis
    robot; IDB: the RMSE of the model's detection map on the run's instance
    (one metric row, {"rmse": ...}); GP/GPI: the tree's evaluations.
    """
    exp, pset, scenario = _context(exp_json)
    if exp.method == "idb":
        instance = cached_instance(scenario.environment, exp.seed % scenario.instance_pool)
        rmse = idb_rmse(plume_model_of(exp, _genes(payload)), instance)
        return EvaluationOutcome(rmse, [{"fitness": rmse, "rmse": rmse}])
    if exp.method == "ei":
        ctl = infotaxis_controller(plume_model_of(exp, _genes(payload)))
    else:
        model = plume_model_of(exp) if exp.method == "gpi" else None
        ctl = compile_controller(pset, genome_of_payload(pset, payload), model)
    return evaluate(ctl, scenario, exp.seed, generation, index)


def controller_of(exp: ExperimentConfig, payload: dict[str, Any]) -> CompiledController:
    """The compiled controller a payload stands for (an Infotaxis robot for EI/IDB)."""
    if is_ga(exp):
        return infotaxis_controller(plume_model_of(exp, _genes(payload)))
    pset = primitive_set_of(exp)
    model = plume_model_of(exp) if exp.method == "gpi" else None
    return compile_controller(pset, genome_of_payload(pset, payload), model)


class RunEngine:
    """The engine of one experiment (GP, GPI: GPEngine; EI, IDB: GAEngine) behind
    a payload/bytes interface."""

    def __init__(self, exp: ExperimentConfig) -> None:
        self.exp = exp
        self.exp_json = exp.model_dump_json()
        self.pset = primitive_set_of(exp)
        self.ga = GAEngine(ga_config_of(exp)) if is_ga(exp) else None
        self.engine = GPEngine(self.pset, gp_config_of(exp))

    def init(self) -> Any:
        if self.ga is not None:
            return self.ga.init(self.exp.seed)
        return self.engine.init(self.exp.seed)

    def ask(self, state: Any) -> list[dict[str, Any]]:
        if self.ga is not None:
            return [{"genes": [float(v) for v in x]} for x in self.ga.ask(state)]
        return [payload_of_genome(g) for g in self.engine.ask(state)]

    def tell(self, state: Any, fitness: np.ndarray) -> Any:
        if self.ga is not None:
            return self.ga.tell(state, fitness)
        return self.engine.tell(state, fitness)

    def dumps(self, state: Any) -> bytes:
        """The state as bytes; :meth:`loads` gives it back exactly (older blobs too)."""
        if self.ga is not None:
            return ga_state_to_bytes(state)
        return state_to_bytes(self.pset, state)

    def loads(self, data: bytes) -> Any:
        if self.ga is not None:
            return ga_state_from_bytes(data)
        return state_from_bytes(self.pset, data)

    def generation(self, state: Any) -> int:
        return int(state.generation)

    def population(self, state: Any) -> tuple[list[dict[str, Any]], np.ndarray]:
        """The surviving population (after the last tell) and its fitness."""
        if isinstance(state, GAState):
            return ([{"genes": [float(v) for v in x]} for x in state.population],
                    np.asarray(state.fitness))
        return [payload_of_genome(g) for g in state.population], np.asarray(state.fitness)

    def best(self, state: Any) -> tuple[dict[str, Any], float]:
        """The best of the surviving population and its fitness (the first on ties, as
        ``np.argmin`` over :meth:`population` picks), converting only that individual."""
        if isinstance(state, GAState):
            payloads, f = self.population(state)
            i = int(np.argmin(f))
            return payloads[i], float(f[i])
        i = int(np.argmin(state.fitness))
        return payload_of_genome(state.population[i]), float(state.fitness[i])

    def fitness(self, state: Any) -> np.ndarray:
        """Fitness of the surviving population, in :meth:`population` order."""
        return np.asarray(state.fitness)

    def sizes(self, state: Any) -> np.ndarray:
        """:meth:`size` of every surviving individual, without building payloads."""
        if isinstance(state, GAState):
            return np.full(len(state.population), state.population.shape[1])
        return np.array([len(g) for g in state.population], dtype=np.int64)

    def genotype_keys(self, state: Any) -> list[bytes]:
        """One key per surviving individual, equal exactly when the two payloads are:
        the bytes of what :func:`payload_of_genome` writes (symbol ids, then the used
        parameter values; a NaN's bits never count) or of the GA genes. 2 ms for 500
        trees instead of 12 for their payloads' reprs."""
        if isinstance(state, GAState):
            return [np.asarray(row, dtype=np.float64).tobytes()
                    for row in np.asarray(state.population)]
        return [g.sym.tobytes() + g.par[~np.isnan(g.par)].tobytes() for g in state.population]

    def size(self, payload: dict[str, Any]) -> int:
        """Nodes of a tree; genes of a GA vector."""
        return len(payload["genes"]) if "genes" in payload else len(payload["sym"])

    def describe(self, payload: dict[str, Any]) -> str:
        """The individual as a person reads it (thesis pseudo-code, or the parameters)."""
        if self.ga is not None:
            return format_infotaxis_genes(_genes(payload))
        return render(self.pset, genome_of_payload(self.pset, payload))
