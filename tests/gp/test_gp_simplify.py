"""simplify() removes introns and never changes behaviour."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from common.gp import Genome, Node, ant_primitives, genome_from_nodes, simplify, validate
from common.gp.benchmarks import AntProblem, ant_trace, predict
from tests.gp.gp_strategies import PSETS, trees

ANT = ant_primitives()


def ant(*names: str) -> Genome:
    return genome_from_nodes(ANT, [Node(n, {}) for n in names])


def _with_introns(g: Genome, rng: np.random.Generator) -> Genome:
    """Wrap random subtrees in If(C, X, X) and If(C, If(C, X, Y), Z) patterns."""
    from common.gp._kernels import subtree_ends

    for _ in range(3):
        ends = subtree_ends(g.sym, ANT.arity_array())
        i = int(rng.integers(len(g)))
        sub_sym, sub_par = g.sym[i:ends[i]], g.par[i:ends[i]]
        j = int(rng.integers(len(g)))
        other_sym, other_par = g.sym[j:ends[j]], g.par[j:ends[j]]
        if_food = np.array([ANT.index("IfFoodAhead")], dtype=np.int32)
        empty = np.empty((1, 0))
        if rng.random() < 0.5:  # If(C, X, X)
            new_sym = np.concatenate((if_food, sub_sym, sub_sym))
            new_par = np.concatenate((empty, sub_par, sub_par))
        else:  # If(C, If(C, X, Y), Y'), the inner else can never run
            new_sym = np.concatenate((if_food, if_food, sub_sym, other_sym, other_sym))
            new_par = np.concatenate((empty, empty, sub_par, other_par, other_par))
        g = Genome(np.concatenate((g.sym[:i], new_sym, g.sym[ends[i]:])),
                   np.concatenate((g.par[:i], new_par, g.par[ends[i]:])))
    return g


@settings(max_examples=60, deadline=None)
@given(data=st.data(), seed=st.integers(0, 2**32 - 1))
def test_simplify_keeps_the_ant_trajectory_on_both_trails(data: st.DataObject, seed: int) -> None:
    g = _with_introns(data.draw(trees(ANT)), np.random.default_rng(seed))
    s = simplify(ANT, g)
    validate(ANT, s)
    assert len(s) < len(g)  # the injected introns are gone
    for trail in ("santa_fe", "los_altos"):
        problem = AntProblem(trail)
        assert np.array_equal(ant_trace(problem, g), ant_trace(problem, s))
    assert simplify(ANT, s) == s  # idempotent


def test_equal_branches_collapse() -> None:
    assert simplify(ANT, ant("IfFoodAhead", "move", "move")) == ant("move")


def test_repeated_condition_drops_the_dead_branch() -> None:
    g = ant("IfFoodAhead", "IfFoodAhead", "move", "left", "right")
    assert simplify(ANT, g) == ant("IfFoodAhead", "move", "right")
    # Progn's first child still knows the outcome...
    g = ant("IfFoodAhead", "Progn", "IfFoodAhead", "move", "left", "right", "left")
    assert simplify(ANT, g) == ant("IfFoodAhead", "Progn", "move", "right", "left")


def test_condition_after_an_action_is_kept() -> None:
    # ...but not after an action has run: the ant may now face food
    g = ant("IfFoodAhead", "Progn", "left", "IfFoodAhead", "move", "right", "right")
    assert simplify(ANT, g) == g


@settings(max_examples=60, deadline=None)
@given(data=st.data(), name=st.sampled_from(["regression1", "regression2"]))
def test_regression_simplify_keeps_outputs(data: st.DataObject, name: str) -> None:
    pset = PSETS[name]
    g = data.draw(trees(pset))
    s = simplify(pset, g)
    assert len(s) <= len(g)
    x = np.random.default_rng(0).uniform(-3, 3, size=(50, 2))[:, : int(name[-1])]
    with np.errstate(all="ignore"):
        assert np.array_equal(predict(pset, g, x), predict(pset, s, x), equal_nan=True)
