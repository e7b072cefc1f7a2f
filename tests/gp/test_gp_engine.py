"""Ask/tell engine: determinism, exact serialise/restore mid-run, elitism, contracts."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from common.gp import (
    GPConfig,
    GPEngine,
    GPState,
    depth,
    genome_from_json,
    genome_to_json,
    state_from_bytes,
    state_from_json,
    state_to_bytes,
    state_to_json,
    validate,
)
from common.gp.benchmarks import AntProblem, RegressionProblem
from common.selection import immigrant_counts
from tests.gp.gp_strategies import PSETS


def _run(engine: GPEngine, problem: AntProblem | RegressionProblem, state: GPState,
         n: int) -> list[GPState]:
    out = []
    for _ in range(n):
        state = engine.tell(state, problem.evaluate(engine.ask(state)))
        out.append(state)
    return out


def _same(s: GPState, t: GPState) -> bool:
    return (s.generation == t.generation and s.population == t.population
            and np.array_equal(s.fitness, t.fitness) and s.pending == t.pending
            and s.rng_state == t.rng_state)


@pytest.mark.parametrize("algorithm", ["sgp", "g1", "gr", "gh"])
def test_same_seed_same_generations_and_restore_mid_run(algorithm: str) -> None:
    problem = RegressionProblem("koza1", 7)
    engine = GPEngine(problem.pset, GPConfig(algorithm=algorithm, population_size=80))  # type: ignore[arg-type]
    straight = _run(engine, problem, engine.init(11), 8)
    again = _run(engine, problem, engine.init(11), 8)
    assert all(_same(s, t) for s, t in zip(straight, again, strict=True))
    # persist after generation 4 (bytes for a DB blob, JSON text for an API) and resume
    mid = straight[3]
    for restored in (state_from_bytes(problem.pset, state_to_bytes(problem.pset, mid)),
                     state_from_json(problem.pset,
                                     json.loads(json.dumps(state_to_json(problem.pset, mid))))):
        assert _same(restored, mid)
        resumed = _run(engine, problem, restored, 4)
        assert all(_same(s, t) for s, t in zip(resumed, straight[4:], strict=True))


def test_different_seeds_differ() -> None:
    problem = AntProblem("santa_fe")
    engine = GPEngine(problem.pset, GPConfig(population_size=60))
    a = _run(engine, problem, engine.init(1), 2)[-1]
    b = _run(engine, problem, engine.init(2), 2)[-1]
    assert a.population != b.population


def test_non_finite_fitness_survives_serialisation() -> None:
    problem = AntProblem("santa_fe")
    engine = GPEngine(problem.pset, GPConfig(population_size=40))
    state = engine.init(3)
    fit = problem.evaluate(engine.ask(state))
    fit[0], fit[1] = np.inf, np.nan
    state = engine.tell(state, fit)
    blob = state_to_bytes(problem.pset, state)
    back = state_from_bytes(problem.pset, blob)
    assert back.fitness[0] == np.inf and back.fitness[1] == np.inf  # NaN is told as +inf
    assert _same(back, state)


def test_ask_is_pure_and_tell_checks_its_input() -> None:
    problem = AntProblem("santa_fe")
    engine = GPEngine(problem.pset, GPConfig(population_size=40))
    state = engine.init(4)
    assert engine.ask(state) == engine.ask(state)
    with pytest.raises(ValueError, match="expected 40 fitness values"):
        engine.tell(state, np.zeros(39))
    other = GPEngine(problem.pset, GPConfig(population_size=40, algorithm="sgp"))
    with pytest.raises(ValueError, match="another config"):
        other.ask(state)


def test_generation_structure_elitism_and_sizes() -> None:
    problem = AntProblem("santa_fe")
    config = GPConfig(algorithm="g1", population_size=100)
    engine = GPEngine(problem.pset, config)
    state = engine.init(5)
    assert len(engine.ask(state)) == 100
    best = []
    for _ in range(6):
        prev = state
        state = engine.tell(state, problem.evaluate(engine.ask(state)))
        assert len(state.population) == 100
        assert len(engine.ask(state)) == 97  # everything but the elite of 3
        if prev.population:
            elite = np.argsort(prev.fitness, kind="stable")[:3]
            assert state.population[:3] == tuple(prev.population[i] for i in elite)
        best.append(state.best()[1])
    assert all(x >= y for x, y in itertools.pairwise(best))  # elitism: never worse
    assert state.evaluations == 100 + 5 * 97


def test_pending_genomes_are_json_serialisable() -> None:
    problem = AntProblem("santa_fe")
    engine = GPEngine(problem.pset, GPConfig(population_size=40))
    for g in engine.ask(engine.init(6)):
        assert genome_from_json(problem.pset, json.loads(json.dumps(
            genome_to_json(problem.pset, g)))) == g


def test_immigrant_counts_scale_with_population() -> None:
    assert immigrant_counts(500) == (35, 15)
    assert immigrant_counts(100) == (7, 3)
    assert immigrant_counts(50) == (4, 2)  # 3.5 and 1.5 round half up
    assert GPConfig(population_size=200).immigrants == (14, 6)
    with pytest.raises(ValueError, match="no room for variation"):
        GPConfig(population_size=10, random_immigrants=5, elitist_immigrants=2)


@pytest.mark.parametrize("name", sorted(PSETS))
@pytest.mark.parametrize("algorithm", ["sgp", "gh"])
def test_every_bred_genome_is_valid_for_every_set(name: str, algorithm: str) -> None:
    pset = PSETS[name]
    engine = GPEngine(pset, GPConfig(algorithm=algorithm, population_size=60,  # type: ignore[arg-type]
                                     mutation="chapter3"))
    state = engine.init(8)
    rng = np.random.default_rng(9)
    for _ in range(4):
        state = engine.tell(state, rng.random(len(engine.ask(state))))  # random fitness
        for g in engine.ask(state):
            validate(pset, g)
            assert depth(pset, g) <= 17
