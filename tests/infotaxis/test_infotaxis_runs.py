"""EI, IDB and GPI through the one facade (Method / evaluate_payload) and the configs."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from common.config import ConfigError, ExperimentConfig, load_experiment, parse_experiment
from common.controllers._compile import INFOTAXIS_OP
from common.evolution import evaluate_payload, evolve, genome_of_payload, method_of
from common.gp import render

EXPERIMENTS = [f"{m}_{e}_{s}" for m in ("ei", "gpi") for e in ("stable", "meandering",
               "intermittent") for s in ("corner", "border", "scattered")] + \
    [f"idb_{e}" for e in ("stable", "meandering", "intermittent")]


@pytest.mark.parametrize("name", [*EXPERIMENTS, "ei_short", "idb_short", "gpi_short", "quick"])
def test_bundled_experiments_load(name: str) -> None:
    exp = load_experiment(name)
    assert exp.method == name.split("_")[0] if name != "quick" else exp.method == "gp"
    if exp.method == "gpi":
        assert exp.infotaxis.df is not None and exp.update_every_steps == 4
    if name == "gpi_stable_corner":  # thesis Table 4.15, EI stable/corner
        assert (exp.infotaxis.df, exp.infotaxis.r, exp.infotaxis.tau) == (0.2832, 91.15, 3.833)


def test_gpi_needs_parameters_and_a_real_file() -> None:
    with pytest.raises(ValueError, match="method gpi needs"):
        ExperimentConfig(name="x", method="gpi")
    with pytest.raises(ValueError, match="unknown Infotaxis parameters file 'no_such_file'"):
        parse_experiment({"name": "x", "method": "gpi",
                          "infotaxis": {"params_file": "no_such_file"}})
    # the model itself reads nothing: an unread params_file leaves gpi without parameters
    with pytest.raises(ValueError, match="method gpi needs"):
        ExperimentConfig.model_validate({"name": "x", "method": "gpi",
                                         "infotaxis": {"params_file": "ei_stable_corner"}})
    with pytest.raises(ValueError, match="all of df, r, tau"):
        ExperimentConfig.model_validate({"name": "x", "infotaxis": {"df": 1.0}})
    assert issubclass(ConfigError, ValueError)


def test_params_file_from_an_ei_run(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "best.json"
    path.write_text(json.dumps({"format": "plumeforge.infotaxis-params/1", "df": 0.5,
                                "r": 12.0, "tau": 40.0}))
    exp = parse_experiment({"name": "x", "method": "gpi",
                            "infotaxis": {"params_file": str(path)}})
    again = ExperimentConfig.model_validate_json(exp.model_dump_json())  # what a worker gets
    assert (again.infotaxis.df, again.infotaxis.r, again.infotaxis.tau) == (0.5, 12.0, 40.0)


@pytest.mark.parametrize("method", ["ei", "idb", "gpi", "gp"])
def test_every_method_through_the_facade(method: str) -> None:
    extra = {"infotaxis": {"params_file": "ei_stable_corner"}} if method == "gpi" else {}
    exp = parse_experiment({"name": "t", "method": method, "population": 12, "generations": 2,
                            "evaluations": 1, "seed": 3, **extra})
    engine = method_of(exp)
    state = engine.init()
    payloads = engine.ask(state)
    assert len(payloads) == 12
    assert json.loads(json.dumps(payloads)) == payloads  # JSON-ready
    fitness = np.array([evaluate_payload(engine.exp_json, 0, i, p).fitness
                        for i, p in enumerate(payloads)])
    assert np.isfinite(fitness).all() and (fitness >= 0).all()
    again = evaluate_payload(engine.exp_json, 0, 1, payloads[1]).fitness
    assert again == fitness[1]  # seeded by (run seed, generation, index) alone
    state = engine.tell(state, fitness)
    restored = engine.loads(engine.dumps(state))
    assert engine.ask(restored) == engine.ask(state)
    assert engine.dumps(restored) == engine.dumps(state)
    pop, f = engine.population(state)
    assert len(pop) == 12 and f.shape == (12,)
    if method in ("ei", "idb"):
        assert engine.size(pop[0]) == 3
        assert engine.describe(pop[0]).startswith("Infotaxis(Df = ")
        assert method_of(exp).controller(pop[0]).uses_infotaxis


def test_gpi_trees_use_infotaxis_and_render_it() -> None:
    exp = load_experiment("gpi_short")
    engine = method_of(exp)
    payloads = engine.ask(engine.init())
    with_info = [p for p in payloads if INFOTAXIS_OP in method_of(exp).controller(p).op]
    assert with_info, "the initial population should contain Infotaxis() nodes"
    text = engine.describe(with_info[0])
    assert "Infotaxis()" in text
    genome = genome_of_payload(engine.pset, with_info[0])
    assert render(engine.pset, genome) == text


def test_short_idb_run_improves() -> None:
    exp = load_experiment("idb_short")
    result = evolve(exp, lambda payloads, g: np.array(
        [evaluate_payload(exp.model_dump_json(), g, i, p).fitness
         for i, p in enumerate(payloads)]))
    best = [s.best_fitness for s in result.history]
    assert all(b <= a for a, b in itertools.pairwise(best))  # elitism
    assert best[-1] < best[0]
