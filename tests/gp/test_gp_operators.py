"""Variation operators: every offspring parses; SGP respects depth 17; mutation rules."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.gp import (
    Genome,
    ParamSpec,
    PrimitiveSet,
    depth,
    gsyngp_crossover,
    mutate_parameter,
    node_mutation,
    osl_primitives,
    subtree_crossover,
    validate,
)
from common.selection import tournament
from tests.gp.gp_strategies import PSETS, deep_tree, pset_and_pair, trees


@settings(max_examples=150, deadline=None)
@given(case=pset_and_pair(), seed=st.integers(0, 2**32 - 1))
def test_every_offspring_of_every_operator_is_a_valid_tree(
        case: tuple[PrimitiveSet, Genome, Genome], seed: int) -> None:
    pset, a, b = case
    rng = np.random.default_rng(seed)
    children = [subtree_crossover(pset, a, b, rng)]
    children += [gsyngp_crossover(pset, a, b, rng, v).child for v in ("g1", "gr", "gh")]
    children += [node_mutation(pset, a, rng, v) for v in ("chapter3", "chapter4")]
    for child in children:
        validate(pset, child)


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(sorted(PSETS)), seed=st.integers(0, 2**32 - 1),
       da=st.integers(10, 17), db=st.integers(10, 17))
def test_sgp_offspring_never_exceed_depth_17(name: str, seed: int, da: int, db: int) -> None:
    pset = PSETS[name]
    rng = np.random.default_rng(seed)
    a, b = deep_tree(pset, rng, da), deep_tree(pset, rng, db)
    depths = [depth(pset, subtree_crossover(pset, a, b, rng)) for _ in range(20)]
    assert max(depths) <= 17


def test_sgp_depth_limit_binds() -> None:
    # without the restriction, grafting B's depth-17 spine under A's deep nodes would
    # exceed 17; with it, offspring reach the limit but never pass it
    pset = PSETS["ant"]
    rng = np.random.default_rng(3)
    a, b = deep_tree(pset, rng, 17), deep_tree(pset, rng, 17)
    depths = [depth(pset, subtree_crossover(pset, a, b, rng, max_depth=17)) for _ in range(300)]
    assert max(depths) == 17
    unrestricted = [depth(pset, subtree_crossover(pset, a, b, rng, max_depth=10**6))
                    for _ in range(300)]
    assert max(unrestricted) > 17


@settings(max_examples=80, deadline=None)
@given(case=pset_and_pair(), seed=st.integers(0, 2**32 - 1))
def test_mutation_changes_at_most_one_node_and_keeps_the_shape(
        case: tuple[PrimitiveSet, Genome, Genome], seed: int) -> None:
    pset, a, _ = case
    m = node_mutation(pset, a, np.random.default_rng(seed))
    arity = pset.arity_array()
    assert np.array_equal(arity[m.sym], arity[a.sym])
    differs = (m.sym != a.sym) | ~np.all((m.par == a.par) | (np.isnan(m.par) & np.isnan(a.par)),
                                         axis=1)
    assert differs.sum() <= 1


@pytest.mark.parametrize(("variant", "p_symbol"), [("chapter3", 0.5), ("chapter4", 0.25)])
def test_symbol_versus_parameter_split(variant: str, p_symbol: float) -> None:
    pset = osl_primitives()
    par = np.full((3, pset.n_columns), np.nan)
    par[1:, pset.column("d")] = 4.0  # off-domain: every parameter mutation is visible
    g = Genome(np.array([pset.index("Progn"), pset.index("moveUpwind"),
                         pset.index("moveRandom")], dtype=np.int32), par)
    rng = np.random.default_rng(1)
    n_param_nodes = n_symbol = 0
    for _ in range(6000):
        m = node_mutation(pset, g, rng, variant)  # type: ignore[arg-type]
        changed = np.flatnonzero(m.sym != g.sym)
        if changed.size and changed[0] > 0:
            n_symbol += 1
        if changed.size == 0 and not np.array_equal(m.par, g.par, equal_nan=True):
            n_param_nodes += 1
    # 2 of 3 nodes have a parameter; Progn always changes symbol
    frac = n_symbol / (n_symbol + n_param_nodes)
    assert abs(frac - p_symbol) < 0.03


@pytest.mark.parametrize(("variant", "sigma"), [("chapter3", 0.075), ("chapter4", 2.0)])
def test_numeric_parameter_mutation_redraws_or_adds_gaussian(variant: str, sigma: float) -> None:
    p = ParamSpec("d", "real", (0.25, 0.5, 1.0))  # width 0.75
    rng = np.random.default_rng(2)
    out = np.array([mutate_parameter(p, 4.0, rng, variant) for _ in range(20000)])  # type: ignore[arg-type]
    redrawn = np.isin(out, [0.25, 0.5, 1.0])
    assert abs(redrawn.mean() - 0.5) < 0.02
    moved = out[~redrawn] - 4.0
    assert abs(moved.mean()) < 0.05 * sigma + 0.01
    assert abs(moved.std() - sigma) < 0.05 * sigma  # no clamping to the domain


def test_chapter4_sigma_floor_is_0_1() -> None:
    p = ParamSpec("t", "real", low=1.0, high=500.0)
    rng = np.random.default_rng(4)
    out = np.array([mutate_parameter(p, 0.05, rng, "chapter4") for _ in range(20000)])
    moved = out[out < 1.0] - 0.05  # redraws land in [1, 500]
    assert abs(moved.std() - 0.1) < 0.01


def test_categorical_mutation_always_picks_another_value() -> None:
    p = ParamSpec("nt", "categorical", ("all", "so", "nso"))
    rng = np.random.default_rng(5)
    out = [mutate_parameter(p, 1.0, rng, "chapter4") for _ in range(3000)]
    assert set(out) == {0.0, 2.0}
    assert abs(out.count(0.0) / 3000 - 0.5) < 0.04


def test_tournament_of_two_prefers_the_lower_fitness() -> None:
    fitness = np.arange(100, dtype=np.float64)
    winners = tournament(fitness, np.random.default_rng(6), 20000, size=2)
    # P(winner = k) = (2(N - k) - 1) / N² for size-2 tournaments with replacement
    expected_mean = sum(k * (2 * (100 - k) - 1) for k in range(100)) / 100**2
    assert abs(winners.mean() - expected_mean) < 0.6


@settings(max_examples=30, deadline=None)
@given(data=st.data(), seed=st.integers(0, 2**32 - 1))
def test_ant_children_differ_from_parents_sometimes(data: st.DataObject, seed: int) -> None:
    pset = PSETS["ant"]
    a = data.draw(trees(pset))
    rng = np.random.default_rng(seed)
    assert any(node_mutation(pset, a, rng) != a for _ in range(5))
