"""The evolution methods behind one interface: what is evolved, and how it is shown.

A :class:`Method` is everything the coordinator, the workers, the API, the
CLI and the dashboard need to know about one kind of run (docs/methods.md):
- the engine, as ask/tell over JSON-ready *payloads* (one per individual),
  with the whole state (generator included) as bytes;
- a payload's controller, its evaluation (seeded by run seed, generation and
  index alone, so a run gives the same numbers whoever evaluates it), its
  size, its text (and its text without introns), the text a person edits
  back into a controller, and the file `evolve --save` writes;
- the range of its fitness, and a :meth:`Method.view` of what a dashboard
  shows for it.

The built-in methods are registered in :data:`METHODS` by name (the
experiment's ``method``): ``gp`` (GSynGP or standard GP trees over the OSL
behaviours), ``gpi`` (GPInfotaxis: trees with ``Infotaxis()``), ``ei`` (a GA
over Infotaxis's Df, R, tau; fitness F1–F3 of Infotaxis searches) and
``idb`` (the same GA; fitness the detection-map RMSE). A new method is a
subclass plus :func:`register_method`.
"""

from __future__ import annotations

import json
from abc import ABC, abstractmethod
from functools import cached_property, lru_cache
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import ValidationError

from common.config import (
    INFOTAXIS_PARAMS_FORMAT,
    ExperimentConfig,
    load_environment,
    register_method_name,
)
from common.controllers import (
    CompiledController,
    EvaluationOutcome,
    Scenario,
    compile_controller,
    evaluate,
    infotaxis_controller,
    outcome_error,
    parse_controller,
    write_controller,
)
from common.evolution._parameters import format_infotaxis_genes, parse_infotaxis_genes
from common.evolution._payloads import genome_of_payload, payload_of_genome, payload_sha256
from common.ga import GAConfig, GAEngine, ga_state_from_bytes, ga_state_to_bytes
from common.gp import (
    GPConfig,
    GPEngine,
    PrimitiveSet,
    osl_primitives,
    render,
    simplify,
    state_from_bytes,
    state_to_bytes,
)
from common.infotaxis import PlumeModel, idb_rmse
from common.sim import cached_instance

__all__ = [
    "METHODS",
    "Method",
    "Payload",
    "evaluate_payload",
    "method_class",
    "method_of",
    "plume_model_of",
    "register_method",
    "scenario_of",
]

Payload = dict[str, Any]

# F1 sums 2 terms, F2 3 and F3 5, each in [0, 1] (common/controllers/_fitness.py)
_FITNESS_TERMS = {"F1": 2, "F2": 3, "F3": 5}
_ROUNDING = 1e-6  # slack for float sums at the bounds (t/T = 1 when time runs out)


def scenario_of(exp: ExperimentConfig) -> Scenario:
    """The scenario (environment, start, robots, fitness) of an experiment."""
    return Scenario(load_environment(exp.environment), exp.start, exp.robots, exp.fitness,
                    exp.evaluations, exp.instance_pool, exp.start_poses)


def plume_model_of(exp: ExperimentConfig, genes: list[float] | None = None) -> PlumeModel:
    """Infotaxis's model: `genes` (df, r, tau) for EI/IDB, else the experiment's own."""
    info = exp.infotaxis
    df, r, tau = genes if genes is not None else (info.df, info.r, info.tau)
    if df is None or r is None or tau is None:
        raise ValueError(f"experiment {exp.name!r} has no Infotaxis parameters")
    env = load_environment(exp.environment)
    return PlumeModel(float(df), float(r), float(tau), info.sensor_radius_m, info.cell_m,
                      exp.update_every_steps, success_radius_m=env.success_radius_m)


def _engine_config(cls: type[Any], **fields: Any) -> Any:
    """An engine's config from an experiment's fields. The experiment checked each field;
    what is left are relations between them (an elite leaving no room for offspring),
    raised as a ValueError in plain words."""
    try:
        return cls(**fields)
    except ValidationError as err:
        raise ValueError("; ".join(e["msg"].removeprefix("Value error, ")
                                   for e in err.errors())) from None


class Method(ABC):
    """One experiment's method: engine, payloads, controllers and their presentation."""

    name: ClassVar[str]  # the experiment's `method`
    individual: ClassVar[str]  # what an individual is to a person: "controller", "parameters"
    size_unit: ClassVar[str]  # what `size` counts
    edit_hint: ClassVar[str]  # how the editor's text is written
    parameters: ClassVar[tuple[str, ...]] = ()  # the experiment fields only this method reads

    def __init__(self, exp: ExperimentConfig) -> None:
        self.exp = exp

    # -- the engine ------------------------------------------------------------------
    @abstractmethod
    def init(self) -> Any:
        """Generation 0's state, from the experiment's seed."""

    @abstractmethod
    def ask(self, state: Any) -> list[Payload]:
        """The individuals to evaluate next, as payloads."""

    @abstractmethod
    def tell(self, state: Any, fitness: np.ndarray) -> Any:
        """The next state, from the fitness of the asked individuals (ask order)."""

    @abstractmethod
    def dumps(self, state: Any) -> bytes:
        """The state as bytes; :meth:`loads` gives it back exactly (older blobs too)."""

    @abstractmethod
    def loads(self, data: bytes) -> Any: ...

    @abstractmethod
    def payloads(self, state: Any, indices: list[int] | None = None) -> list[Payload]:
        """Payloads of the surviving population (after the last tell), all or some."""

    @abstractmethod
    def sizes(self, state: Any) -> np.ndarray:
        """:meth:`size` of every surviving individual, without building payloads."""

    @abstractmethod
    def genotype_keys(self, state: Any) -> list[bytes]:
        """One key per surviving individual, equal exactly when two payloads are."""

    def generation(self, state: Any) -> int:
        return int(state.generation)

    def fitness(self, state: Any) -> np.ndarray:
        """Fitness of the surviving population, in :meth:`population` order."""
        return np.asarray(state.fitness)

    def population(self, state: Any) -> tuple[list[Payload], np.ndarray]:
        """The surviving population and its fitness."""
        return self.payloads(state), self.fitness(state)

    def best(self, state: Any) -> tuple[Payload, float]:
        """The best survivor and its fitness (the first on ties, as ``np.argmin``),
        converting only that individual."""
        f = self.fitness(state)
        i = int(np.argmin(f))
        return self.payloads(state, [i])[0], float(f[i])

    # -- one individual --------------------------------------------------------------
    @abstractmethod
    def size(self, payload: Payload) -> int: ...

    @abstractmethod
    def controller(self, payload: Payload) -> CompiledController:
        """The compiled controller a payload stands for; ValueError when malformed."""

    @abstractmethod
    def describe(self, payload: Payload) -> str:
        """The individual as a person reads it, and as :meth:`parse` reads it back."""

    @abstractmethod
    def parse(self, text: str) -> CompiledController:
        """A controller from edited text; ValueError saying what is wrong."""

    @abstractmethod
    def save(self, path: Path, payload: Payload, fitness: float, validation_success: float,
             source: str) -> None:
        """Write the individual as a file a later run or command reads back."""

    def simplified(self, payload: Payload) -> Payload:
        """The same individual without what never runs (introns); itself by default."""
        return payload

    def headline(self, payload: Payload) -> str:
        """What a one-line summary says about the individual besides its fitness."""
        return self.name

    def evaluate(self, payload: Payload, generation: int, index: int) -> EvaluationOutcome:
        """Fitness and per-evaluation metrics of individual `index` of `generation`."""
        return evaluate(self.controller(payload), self.scenario, self.exp.seed, generation,
                        index)

    def outcome_error(self, fitness: float, metrics: list[dict[str, float]]) -> str:
        """Why a handed-in (fitness, metrics) cannot be an evaluation of this method ("" when
        it can): the fitness recomputed from the metrics, bit for bit
        (common.controllers.outcome_error). Every result is checked so, in the coordinator."""
        return outcome_error(self.scenario, fitness, metrics)

    def cache_key(self, payload: Payload) -> str | None:
        """Equal for two individuals whose evaluations in this run are equal (the
        evaluation cache, common/evolution/_cache.py), when start poses are per trial: the
        hash of the individual (`evaluation_cache: genome`) or of the individual without
        its introns (`intron_free`); None when every evaluation draws its own poses or the
        cache is off."""
        mode = self.exp.evaluation_cache
        if self.scenario.start_poses != "per_trial" or mode == "off":
            return None
        return payload_sha256(self.simplified(payload) if mode == "intron_free" else payload)

    # -- what the run's numbers mean -------------------------------------------------------
    @cached_property
    def scenario(self) -> Scenario:
        return scenario_of(self.exp)

    @cached_property
    def exp_json(self) -> str:
        """The experiment as jobs carry it (and :func:`evaluate_payload` reads it)."""
        return self.exp.model_dump_json()

    def fitness_range(self) -> tuple[float, float]:
        """The values an individual's fitness can take: a result outside is refused.

        The mean over evaluations of F1, F2 or F3, whose terms d/D, t/T, t_p/t, u
        and l each lie in [0, 1].
        """
        return -_ROUNDING, float(_FITNESS_TERMS[self.exp.fitness]) + _ROUNDING

    @classmethod
    def fitness_label(cls, exp: ExperimentConfig) -> str:
        return f"fitness {exp.fitness} (lower is better)"

    @classmethod
    def title(cls, exp: ExperimentConfig) -> str:
        return cls.name.upper()

    @classmethod
    def view(cls, exp: ExperimentConfig) -> dict[str, Any]:
        """What a client shows for this method (the dashboard reads nothing else); cheap:
        no engine is built."""
        return {"name": cls.name, "title": cls.title(exp), "individual": cls.individual,
                "size_unit": cls.size_unit, "fitness_label": cls.fitness_label(exp),
                "code_views": ["simplified", "plain"] if cls.simplifies else ["plain"],
                "edit_hint": cls.edit_hint}

    simplifies: ClassVar[bool] = False  # whether `simplified` can differ from the payload

    @classmethod
    def schema(cls) -> dict[str, Any]:
        """The method for a client choosing one: what it evolves, and the JSON schema of the
        experiment fields it reads besides those every method reads (GET /api/methods)."""
        full = ExperimentConfig.model_json_schema()
        shared = [f for f in full["properties"] if f not in _SPECIFIC]
        return {"name": cls.name, "individual": cls.individual, "size_unit": cls.size_unit,
                "edit_hint": cls.edit_hint, "doc": (cls.__doc__ or "").strip(),
                "parameters": {f: full["properties"][f] for f in cls.parameters},
                "shared_parameters": shared, "$defs": full.get("$defs", {})}


class TreeMethod(Method):
    """GSynGP or standard GP trees over the OSL behaviours (thesis chapter 4)."""

    name = "gp"
    individual = "controller"
    size_unit = "tree size (nodes)"
    parameters: ClassVar[tuple[str, ...]] = ("algorithm", "primitives", "mutation",
                                             "mutation_rate", "init_max_depth")
    edit_hint = "Change any parameter (or the tree itself) in the thesis's notation"
    simplifies = True
    uses_infotaxis = False

    def __init__(self, exp: ExperimentConfig) -> None:
        super().__init__(exp)
        self.pset: PrimitiveSet = osl_primitives(team=exp.primitives == "osl_team",
                                                 infotaxis=self.uses_infotaxis)
        self.engine = GPEngine(self.pset, _engine_config(
            GPConfig, algorithm=exp.algorithm, population_size=exp.population,
            crossover_rate=exp.crossover_rate, mutation_rate=exp.mutation_rate,
            elite_size=exp.elite_size, init_max_depth=exp.init_max_depth,
            mutation=exp.mutation))

    def model(self) -> PlumeModel | None:
        """The Infotaxis model the trees' Infotaxis() nodes use (none for plain GP)."""
        return None

    def init(self) -> Any:
        return self.engine.init(self.exp.seed)

    def ask(self, state: Any) -> list[Payload]:
        return [payload_of_genome(g) for g in self.engine.ask(state)]

    def tell(self, state: Any, fitness: np.ndarray) -> Any:
        return self.engine.tell(state, fitness)

    def dumps(self, state: Any) -> bytes:
        return state_to_bytes(self.pset, state)

    def loads(self, data: bytes) -> Any:
        return state_from_bytes(self.pset, data)

    def payloads(self, state: Any, indices: list[int] | None = None) -> list[Payload]:
        genomes = state.population if indices is None else [state.population[i]
                                                             for i in indices]
        return [payload_of_genome(g) for g in genomes]

    def sizes(self, state: Any) -> np.ndarray:
        return np.array([len(g) for g in state.population], dtype=np.int64)

    def genotype_keys(self, state: Any) -> list[bytes]:
        """The bytes of what :func:`payload_of_genome` writes (symbol ids, then the used
        parameter values; a NaN's bits never count): 2 ms for 500 trees."""
        return [g.sym.tobytes() + g.par[~np.isnan(g.par)].tobytes() for g in state.population]

    def size(self, payload: Payload) -> int:
        return len(payload["sym"])

    def controller(self, payload: Payload) -> CompiledController:
        return compile_controller(self.pset, genome_of_payload(self.pset, payload), self.model())

    def describe(self, payload: Payload) -> str:
        return render(self.pset, genome_of_payload(self.pset, payload))

    def parse(self, text: str) -> CompiledController:
        return compile_controller(self.pset, parse_controller(text, self.pset,
                                                              "<posted controller>"),
                                  self.model())

    def simplified(self, payload: Payload) -> Payload:
        return payload_of_genome(simplify(self.pset, genome_of_payload(self.pset, payload)))

    def headline(self, payload: Payload) -> str:
        return (f"{self.size(payload)} nodes, {self.size(self.simplified(payload))} after "
                "removing introns")

    def save(self, path: Path, payload: Payload, fitness: float, validation_success: float,
             source: str) -> None:
        """A controller file (docs/controllers.md) of the tree without introns."""
        genome = genome_of_payload(self.pset, self.simplified(payload))
        write_controller(path, self.pset, genome, header=f"evolved by plumeforge: "
                         f"{self.exp.name}, seed {self.exp.seed}, fitness {fitness:.6f}, "
                         f"{source}")

    @classmethod
    def title(cls, exp: ExperimentConfig) -> str:
        return f"{cls.name.upper()} {exp.algorithm}"


class GPInfotaxisMethod(TreeMethod):
    """GPInfotaxis: trees with ``Infotaxis()`` among the terminals, fixed model (4.4)."""

    name = "gpi"
    uses_infotaxis = True
    parameters = (*TreeMethod.parameters, "infotaxis")

    def model(self) -> PlumeModel:
        return plume_model_of(self.exp)


class InfotaxisGAMethod(Method):
    """EI: a GA over Infotaxis's (Df, R, tau); fitness F1–F3 of Infotaxis searches (4.3)."""

    name = "ei"
    individual = "parameters"
    size_unit = "genes"
    parameters: ClassVar[tuple[str, ...]] = ("ga_mutation_rate", "infotaxis")
    edit_hint = "Change Infotaxis's parameters (Df in m²/s, R in 1/s, tau in s)"

    def __init__(self, exp: ExperimentConfig) -> None:
        super().__init__(exp)
        self.engine = GAEngine(_engine_config(GAConfig, population_size=exp.population,
                                              crossover_rate=exp.crossover_rate,
                                              mutation_rate=exp.ga_mutation_rate,
                                              elite_size=exp.elite_size))

    def init(self) -> Any:
        return self.engine.init(self.exp.seed)

    def ask(self, state: Any) -> list[Payload]:
        return [{"genes": [float(v) for v in x]} for x in self.engine.ask(state)]

    def tell(self, state: Any, fitness: np.ndarray) -> Any:
        return self.engine.tell(state, fitness)

    def dumps(self, state: Any) -> bytes:
        return ga_state_to_bytes(state)

    def loads(self, data: bytes) -> Any:
        return ga_state_from_bytes(data)

    def payloads(self, state: Any, indices: list[int] | None = None) -> list[Payload]:
        rows = state.population if indices is None else state.population[indices]
        return [{"genes": [float(v) for v in x]} for x in rows]

    def sizes(self, state: Any) -> np.ndarray:
        return np.full(len(state.population), state.population.shape[1])

    def genotype_keys(self, state: Any) -> list[bytes]:
        return [np.asarray(row, dtype=np.float64).tobytes()
                for row in np.asarray(state.population)]

    def size(self, payload: Payload) -> int:
        return len(payload["genes"])

    @staticmethod
    def genes(payload: Payload) -> list[float]:
        genes = [float(v) for v in payload["genes"]]
        if len(genes) != 3 or not all(np.isfinite(genes)) or min(genes) <= 0:
            raise ValueError(f"a GA payload needs 3 positive genes (df, r, tau), got {genes}")
        return genes

    def controller(self, payload: Payload) -> CompiledController:
        return infotaxis_controller(plume_model_of(self.exp, self.genes(payload)))

    def describe(self, payload: Payload) -> str:
        return format_infotaxis_genes(self.genes(payload))

    def parse(self, text: str) -> CompiledController:
        try:
            return self.controller({"genes": parse_infotaxis_genes(text)})
        except ValueError as err:
            raise ValueError(f"{err} (a {self.name} run evolves Infotaxis's parameters)"
                             ) from None

    def save(self, path: Path, payload: Payload, fitness: float, validation_success: float,
             source: str) -> None:
        """A best-parameters file (docs/infotaxis.md), which a GPI experiment reads."""
        df, r, tau = payload["genes"]
        exp = self.exp
        path.write_text(json.dumps({
            "format": INFOTAXIS_PARAMS_FORMAT, "method": exp.method,
            "environment": exp.environment, "start": exp.start, "df": df, "r": r, "tau": tau,
            "experiment": exp.name, "seed": exp.seed, "fitness": fitness,
            "validation_success_rate": validation_success,
            "source": f"evolved by plumeforge, {source}"}, indent=2) + "\n")


class DetectionMapGAMethod(InfotaxisGAMethod):
    """IDB: the EI GA, fitness = RMSE between the model's expected detection map and the
    instance's time-averaged binary plume (4.3)."""

    name = "idb"

    def evaluate(self, payload: Payload, generation: int, index: int) -> EvaluationOutcome:
        """One metric row, {"rmse": ...}, on the run's instance."""
        instance = cached_instance(self.scenario.environment,
                                   self.exp.seed % self.scenario.instance_pool)
        rmse = idb_rmse(plume_model_of(self.exp, self.genes(payload)), instance)
        return EvaluationOutcome(rmse, [{"fitness": rmse, "rmse": rmse}])

    def outcome_error(self, fitness: float, metrics: list[dict[str, float]]) -> str:
        """One row, {"fitness": f, "rmse": f}, with f the fitness."""
        if metrics != [{"fitness": fitness, "rmse": fitness}]:
            return f"metrics are not the one row {{fitness, rmse}}, both {fitness!r}"
        return ""

    def cache_key(self, payload: Payload) -> str | None:
        """The genes (unless the cache is off): an RMSE on the run's instance involves no
        start pose."""
        return None if self.exp.evaluation_cache == "off" else payload_sha256(payload)

    def fitness_range(self) -> tuple[float, float]:
        """An RMSE between two maps of probabilities, in [0, 1]."""
        return -_ROUNDING, 1.0 + _ROUNDING

    @classmethod
    def fitness_label(cls, exp: ExperimentConfig) -> str:
        return "detection-map RMSE (lower is better)"


METHODS: dict[str, type[Method]] = {}
# every field some built-in method reads alone; the rest every method reads
_SPECIFIC = {"algorithm", "primitives", "mutation", "mutation_rate", "init_max_depth",
             "ga_mutation_rate", "infotaxis"}


def register_method(cls: type[Method]) -> type[Method]:
    """Make `cls` the method of experiments whose ``method`` is ``cls.name``."""
    METHODS[cls.name] = cls
    register_method_name(cls.name)
    return cls


for _cls in (TreeMethod, GPInfotaxisMethod, InfotaxisGAMethod, DetectionMapGAMethod):
    register_method(_cls)


def method_class(exp: ExperimentConfig) -> type[Method]:
    """The class of an experiment's method."""
    try:
        return METHODS[exp.method]
    except KeyError:
        raise ValueError(f"unknown method {exp.method!r}; allowed: "
                         f"{', '.join(METHODS)}") from None


def method_of(exp: ExperimentConfig) -> Method:
    """The method object of an experiment (its engine built)."""
    return method_class(exp)(exp)


@lru_cache(maxsize=256)  # more than the runs a service evolves at once (a worker, the verifier)
def _method_of_json(exp_json: str) -> Method:
    return method_of(ExperimentConfig.model_validate_json(exp_json))


def evaluate_payload(exp_json: str, generation: int, index: int,
                     payload: Payload) -> EvaluationOutcome:
    """What a worker runs: individual `index` of `generation` of the experiment
    `exp_json` (its JSON, as a job carries it)."""
    return _method_of_json(exp_json).evaluate(payload, generation, index)
