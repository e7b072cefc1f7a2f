"""GA engine: determinism, exact state round trip, operator invariants."""

from __future__ import annotations

import numpy as np
import pytest

from common.ga import EI_BOUNDS, GAConfig, GAEngine, ga_state_from_bytes, ga_state_to_bytes

TARGET = np.array([0.3, 90.0, 4.0])
WIDTH = np.array([b[1] - b[0] for b in EI_BOUNDS])


def sphere(x: np.ndarray) -> np.ndarray:
    return (((x - TARGET) / WIDTH) ** 2).sum(axis=1)


def run(engine: GAEngine, seed: int, generations: int) -> list[np.ndarray]:
    state = engine.init(seed)
    out = []
    for _ in range(generations):
        x = engine.ask(state)
        out.append(x)
        state = engine.tell(state, sphere(x))
    return out


def test_same_seed_identical_generations() -> None:
    engine = GAEngine(GAConfig(population_size=40))
    a, b = run(engine, 7, 6), run(engine, 7, 6)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(run(engine, 8, 1)[0], a[0])


def test_state_round_trip_continues_identically() -> None:
    engine = GAEngine(GAConfig(population_size=30))
    state = engine.init(3)
    for _ in range(3):
        state = engine.tell(state, sphere(engine.ask(state)))
    restored = ga_state_from_bytes(ga_state_to_bytes(state))
    assert ga_state_to_bytes(restored) == ga_state_to_bytes(state)
    for _ in range(4):
        x, y = engine.ask(state), engine.ask(restored)
        np.testing.assert_array_equal(x, y)
        state, restored = engine.tell(state, sphere(x)), engine.tell(restored, sphere(y))
        np.testing.assert_array_equal(state.fitness, restored.fitness)


def test_latin_hypercube_initial_population() -> None:
    n = 50
    x = GAEngine(GAConfig(population_size=n)).ask(GAEngine(GAConfig(population_size=n)).init(0))
    assert x.shape == (n, 3)
    lo = np.array([b[0] for b in EI_BOUNDS])
    strata = np.floor((x - lo) / WIDTH * n).astype(int)
    for g in range(3):  # one point in each of the n equal strata of every gene
        assert sorted(strata[:, g]) == list(range(n))


def test_offspring_within_bounds_elite_kept_and_improves() -> None:
    engine = GAEngine(GAConfig(population_size=60))
    state = engine.init(1)
    first_best = None
    for _ in range(15):
        x = engine.ask(state)
        for g, (lo, hi) in enumerate(EI_BOUNDS):
            assert (x[:, g] >= lo).all() and (x[:, g] <= hi).all()
        prev_best = state.fitness.min() if state.fitness.size else np.inf
        state = engine.tell(state, sphere(x))
        assert state.fitness.min() <= prev_best  # elitism: the best never gets worse
        first_best = first_best if first_best is not None else state.fitness.min()
        assert state.population.shape == (60, 3)  # 3 elite + 57 new after generation 1
    assert state.fitness.min() < 0.5 * first_best


def test_arithmetic_crossover_and_mutation_rate() -> None:
    cfg = GAConfig(population_size=60, crossover_rate=1.0, mutation_rate=0.0,
                   random_immigrants=0, elitist_immigrants=0, elite_size=0)
    engine = GAEngine(cfg)
    state = engine.init(2)
    pop = engine.ask(state)
    state = engine.tell(state, sphere(pop))
    kids = engine.ask(state)
    # every child is the midpoint of two members of the population
    mids = 0.5 * (pop[:, None, :] + pop[None, :, :])
    d = np.abs(mids[None] - kids[:, None, None, :]).max(axis=-1)
    assert (d.min(axis=(1, 2)) < 1e-9).all()
    cfg = GAConfig(population_size=500, crossover_rate=0.0, random_immigrants=0,
                   elitist_immigrants=0, elite_size=0)
    engine = GAEngine(cfg)
    state = engine.init(4)
    pop = engine.ask(state)
    kids = engine.ask(engine.tell(state, np.zeros(500)))
    changed = ~np.isin(kids, pop)
    assert 0.003 < changed.mean() < 0.02  # 1 % per gene (1500 genes)


def test_bad_config_names_the_problem() -> None:
    with pytest.raises(ValueError, match="bounds of df"):
        GAConfig(bounds=((1.0, 0.5), (0.1, 500.0), (0.5, 1000.0)))
    with pytest.raises(ValueError, match="no room"):
        GAConfig(population_size=3)
    with pytest.raises(ValueError, match="another config"):
        GAEngine(GAConfig(population_size=20)).ask(GAEngine(GAConfig(population_size=30)).init(0))
