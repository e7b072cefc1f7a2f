"""GSynGP: LCS masks, distance (Eq. 3.1), geometric steps, G1/GR/GH, parameter merge."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.gp import (
    Genome,
    Node,
    ParamSpec,
    PrimitiveSet,
    Symbol,
    ant_primitives,
    genome_from_nodes,
    genome_nodes,
    gsyngp_crossover,
    gsyngp_distance,
    gsyngp_steps,
    lcs_masks,
    merge_rows,
    osl_primitives,
)
from common.gp._lcs import align
from tests.gp.gp_strategies import pset_and_pair, trees

Case = tuple[PrimitiveSet, Genome, Genome]


def ant(*names: str) -> Genome:
    return genome_from_nodes(ant_primitives(), [Node(n, {}) for n in names])


def test_masks_align_the_lcs_and_mark_the_rest() -> None:
    pset = ant_primitives()
    a = ant("Progn", "IfFoodAhead", "move", "left", "move")
    b = ant("Progn", "left", "move")
    m_a, m_b = lcs_masks(pset, a, b)
    assert len(m_a) == len(m_b)
    common = [x for x, y in zip(m_a, m_b, strict=True) if x == y and x]
    assert common == ["Progn", "left", "move"]  # LCS length 3
    assert sorted(x for x in m_a if x.startswith(("F_", "T_"))) == ["F_IfFoodAhead", "T_move"]
    assert [y for y in m_b if y and y not in common] == []
    # D = i + d + r_f + r_t = 0 + 1 + 0 + 0 with A_f = A_t = 1, B_f = B_t = 0
    assert gsyngp_distance(pset, a, b) == 1
    assert gsyngp_distance(pset, b, a) == 1


def test_one_step_deletes_a_function_and_a_terminal() -> None:
    pset = ant_primitives()
    a = ant("Progn", "IfFoodAhead", "move", "left", "move")
    b = ant("Progn", "left", "move")
    res = gsyngp_crossover(pset, a, b, np.random.default_rng(0), "g1")
    assert res.steps == 1 and res.child == b


@settings(max_examples=100, deadline=None)
@given(case=pset_and_pair())
def test_distance_is_zero_to_itself_and_symmetric(case: Case) -> None:
    pset, a, b = case
    assert gsyngp_distance(pset, a, a) == 0
    d = gsyngp_distance(pset, a, b)
    assert d == gsyngp_distance(pset, b, a)
    # binary trees: D = (|A| + |B|) / 2 − |LCS|
    m_a, m_b = lcs_masks(pset, a, b)
    lcs = sum(1 for x, y in zip(m_a, m_b, strict=True) if x and x == y)
    assert d == (len(a) + len(b)) // 2 - lcs
    assert (d == 0) == bool(np.array_equal(a.sym, b.sym))


@settings(max_examples=100, deadline=None)
@given(case=pset_and_pair(), seed=st.integers(0, 2**32 - 1))
def test_each_step_is_strictly_closer_to_b(case: Case, seed: int) -> None:
    pset, a, b = case
    rng = np.random.default_rng(seed)
    d_prev = gsyngp_distance(pset, a, b)
    current = a
    while d_prev > 0:
        res = gsyngp_steps(pset, current, b, rng, 1)
        assert res.steps == 1  # a valid step exists whenever D > 0
        d_new = gsyngp_distance(pset, res.child, b)
        assert d_new <= d_prev - 1
        current, d_prev = res.child, d_new
    assert np.array_equal(current.sym, b.sym)


@settings(max_examples=100, deadline=None)
@given(case=pset_and_pair(), seed=st.integers(0, 2**32 - 1), k=st.integers(1, 40))
def test_after_k_steps_distance_dropped_by_at_least_k(case: Case, seed: int, k: int) -> None:
    pset, a, b = case
    res = gsyngp_steps(pset, a, b, np.random.default_rng(seed), k)
    assert res.distance == gsyngp_distance(pset, a, b)
    assert res.steps == min(k, res.steps) and res.steps <= k
    assert gsyngp_distance(pset, res.child, b) <= res.distance - res.steps
    if res.steps < k:
        assert gsyngp_distance(pset, res.child, b) == 0  # stopped only on reaching B


@settings(max_examples=100, deadline=None)
@given(case=pset_and_pair(), seed=st.integers(0, 2**32 - 1))
def test_g1_gr_gh_step_counts(case: Case, seed: int) -> None:
    pset, a, b = case
    rng = np.random.default_rng(seed)
    d = gsyngp_distance(pset, a, b)
    half = max(1, int(np.floor(d / 2 + 0.5))) if d else 0
    g1 = gsyngp_crossover(pset, a, b, rng, "g1")
    gr = gsyngp_crossover(pset, a, b, rng, "gr")
    gh = gsyngp_crossover(pset, a, b, rng, "gh")
    assert g1.steps == min(d, 1)
    assert min(d, 1) <= gr.steps <= half
    assert gh.steps == half  # GH: half the distance, round(D/2)
    assert gsyngp_distance(pset, gh.child, b) <= d - half


def test_gr_step_count_is_spread_between_1_and_half_the_distance() -> None:
    pset = ant_primitives()
    a = ant(*(["Progn"] * 20 + ["move"] * 21))
    b = ant(*(["IfFoodAhead"] * 20 + ["left"] * 21))
    rng = np.random.default_rng(0)
    d = gsyngp_distance(pset, a, b)
    assert d == 41
    steps = np.array([gsyngp_crossover(pset, a, b, rng, "gr", max_depth=100).steps
                      for _ in range(400)])  # chains of depth 20: lift the depth limit
    assert steps.min() == 1 and steps.max() == 20  # round(U·20.5) < 21 for U < 1
    assert abs(steps.mean() - d / 4) < 1.0  # round(U(0,1)·D/2) has mean ≈ D/4


def test_extended_merge_thesis_example() -> None:
    # N_d = moveUpwind(d = 0.5) deleted, N_i = moveTowards(nt = so, d = 1.0, r = 5.0)
    # inserted: N_n takes N_i's symbol, the mean of d, N_i's r and nt
    pset = osl_primitives(team=True)
    a = genome_from_nodes(pset, [Node("SO", {}), Node("moveUpwind", {"d": 0.5}),
                                 Node("wanderUpwind", {})])
    b = genome_from_nodes(pset, [Node("SO", {}), Node("moveTowards",
                                                      {"nt": "so", "d": 1.0, "r": 5.0}),
                                 Node("wanderUpwind", {})])
    res = gsyngp_crossover(pset, a, b, np.random.default_rng(0), "g1")
    assert res.distance == 1 and res.steps == 1
    assert genome_nodes(pset, res.child)[1] == Node("moveTowards",
                                                    {"nt": "so", "d": 0.75, "r": 5.0})


def test_shared_categorical_parameter_comes_from_the_deleted_node() -> None:
    pset = osl_primitives(team=True)
    a = genome_from_nodes(pset, [Node("SO", {}), Node("moveAway",
                                                      {"nt": "nso", "d": 0.25, "r": 2.0}),
                                 Node("wanderUpwind", {})])
    b = genome_from_nodes(pset, [Node("SO", {}), Node("moveTowards",
                                                      {"nt": "so", "d": 1.0, "r": 6.0}),
                                 Node("wanderUpwind", {})])
    res = gsyngp_crossover(pset, a, b, np.random.default_rng(1), "g1")
    # k = 1 of the one shared categorical parameter from N_d; numeric ones averaged
    assert genome_nodes(pset, res.child)[1] == Node("moveTowards",
                                                    {"nt": "nso", "d": 0.625, "r": 4.0})


def _two_category_set() -> PrimitiveSet:
    cat = [ParamSpec(n, "categorical", ("p", "q", "r")) for n in ("c1", "c2", "c3")]
    num = ParamSpec("v", "real", low=0.0, high=1.0)
    return PrimitiveSet("merge_test", (Symbol("F", 2),), (
        Symbol("Nd", 0, (cat[0], cat[1], num, ParamSpec("only_d", "real"))),
        Symbol("Ni", 0, (cat[0], cat[1], cat[2], num)),
    ))


@settings(max_examples=100, deadline=None)
@given(vals=st.lists(st.integers(0, 2), min_size=5, max_size=5),
       nums=st.lists(st.floats(-10, 10), min_size=3, max_size=3), pick=st.integers(0, 1))
def test_merge_rule_spec_item_6(vals: list[int], nums: list[float], pick: int) -> None:
    pset = _two_category_set()
    col = pset.column
    nd = np.full(pset.n_columns, np.nan)
    ni = np.full(pset.n_columns, np.nan)
    nd[[col("c1"), col("c2")]] = vals[0], vals[1]
    nd[col("v")], nd[col("only_d")] = nums[0], nums[1]
    ni[[col("c1"), col("c2"), col("c3")]] = vals[2], vals[3], vals[4]
    ni[col("v")] = nums[2]
    out = merge_rows(nd, ni, pset.categorical_columns(), pick)
    assert np.isnan(out[col("only_d")])  # only in N_d: dropped
    assert out[col("c3")] == ni[col("c3")]  # only in N_i: copied
    assert out[col("v")] == pytest.approx((nums[0] + nums[2]) / 2)  # numeric: mean
    shared = [col("c1"), col("c2")]
    from_d = shared[pick]
    from_i = shared[1 - pick]
    assert out[from_d] == nd[from_d] and out[from_i] == ni[from_i]  # k = 1 from N_d


def _same_row(x: np.ndarray, y: np.ndarray) -> bool:
    return bool(np.array_equal(x, y, equal_nan=True))


def _is_one_step_child(pset: PrimitiveSet, a: Genome, b: Genome, child: Genome) -> bool:
    """Whether `child` is A after one GSynGP operation towards B at aligned columns
    (written from the module docstring of _gsyngp_kernel, not from the kernel).

    A kept node is A's node of its column, symbol and parameter row; an inserted
    node is B's node of its column; a replacement is B's node of its column with
    the row merged from the replaced A node's (merge_rows, any k = 1 pick).
    Delete drops a non-common function and terminal of A, insert adds one of each
    of B, replace-F/T swaps a non-common A symbol for a B one of the same kind."""
    col_a, col_b, common = align(a.sym, b.sym)
    arity, cat = pset.arity_array(), pset.categorical_columns()
    a_sym, b_sym, c_sym = a.sym.tolist(), b.sym.tolist(), child.sym.tolist()

    def marked(col: np.ndarray, syms: list[int], functions: bool) -> list[int]:
        return [k for k in range(len(col)) if col[k] >= 0 and not common[k]
                and (arity[syms[col[k]]] > 0) == functions]

    fa, ta = marked(col_a, a_sym, True), marked(col_a, a_sym, False)
    fb, tb = marked(col_b, b_sym, True), marked(col_b, b_sym, False)
    Op = tuple[tuple[int, ...], tuple[int, ...], bool]  # dropped columns, added ones, merge
    delete: list[Op] = [((p, q), (), False) for p in fa for q in ta]
    insert: list[Op] = [((), (p, q), False) for p in fb for q in tb]
    replace: list[Op] = [((p,), (q,), True) for p, q in itertools.chain(
        itertools.product(fa, fb), itertools.product(ta, tb))]  # replace-F, replace-T
    ops = {len(a) - 2: delete, len(a) + 2: insert, len(a): replace}
    for dropped, added, merge in ops.get(len(child), []):
        origin: list[tuple[str, int]] = []  # per child node: ("a", A index) or ("b", column)
        for k in range(len(col_a)):
            if col_a[k] >= 0 and k not in dropped:
                origin.append(("a", int(col_a[k])))
            if k in added:
                origin.append(("b", k))
        if [a_sym[i] if side == "a" else b_sym[col_b[i]] for side, i in origin] != c_sym:
            continue
        rows_ok = True
        for row, (side, i) in zip(child.par, origin, strict=True):
            if side == "a":
                allowed = [a.par[i]]
            elif not merge:
                allowed = [b.par[col_b[i]]]
            else:
                nd, ni = a.par[col_a[dropped[0]]], b.par[col_b[i]]
                shared = int((cat & ~np.isnan(nd) & ~np.isnan(ni)).sum())
                allowed = [merge_rows(nd, ni, cat, k) for k in range(max(1, shared))]
            if not any(_same_row(row, ok) for ok in allowed):
                rows_ok = False
                break
        if rows_ok:
            return True
    return False


@settings(max_examples=50, deadline=None)
@given(data=st.data(), seed=st.integers(0, 2**32 - 1))
def test_offspring_nodes_come_from_the_parents(data: st.DataObject, seed: int) -> None:
    """Each step's child is A with one operation at aligned columns: every node is A's
    node of its column (symbol and parameters) or B's node of its column (inserted, or
    replacing an A node with merged parameters). Checked along up to 3 G1 steps, so
    later steps start from trees holding inserted and merged nodes."""
    pset = osl_primitives(team=True, infotaxis=True)
    a, b = data.draw(trees(pset, max_depth=5)), data.draw(trees(pset, max_depth=5))
    rng = np.random.default_rng(seed)
    current = a
    for _ in range(min(3, gsyngp_distance(pset, a, b))):
        res = gsyngp_crossover(pset, current, b, rng, "g1")
        if res.steps == 0:  # no valid candidate: A comes back unchanged
            assert res.child == current
            break
        assert res.steps == 1
        assert _is_one_step_child(pset, current, b, res.child)
        assert gsyngp_distance(pset, res.child, b) < res.distance
        current = res.child


def test_a_child_with_a_misplaced_parent_node_is_not_a_one_step_child() -> None:
    """The checker rejects what `symbol somewhere in B` let through: B's terminal at
    another column, a B node with A's parameters, and A's node with a changed value."""
    pset = osl_primitives()
    a = genome_from_nodes(pset, [Node("SO", {}), Node("moveUpwind", {"d": 1.0}),
                                 Node("wanderCrosswind", {})])
    b = genome_from_nodes(pset, [Node("SO", {}), Node("moveUpwind", {"d": 0.5}),
                                 Node("wanderDownwind", {})])
    ok = genome_from_nodes(pset, [Node("SO", {}), Node("moveUpwind", {"d": 1.0}),
                                  Node("wanderDownwind", {})])  # replace-T, the only step
    res = gsyngp_crossover(pset, a, b, np.random.default_rng(0), "g1")
    assert res.steps == 1 and res.child == ok and _is_one_step_child(pset, a, b, ok)
    swapped = genome_from_nodes(pset, [Node("SO", {}), Node("wanderDownwind", {}),
                                       Node("moveUpwind", {"d": 1.0})])
    assert not _is_one_step_child(pset, a, b, swapped)  # both symbols are in B
    wrong_value = genome_from_nodes(pset, [Node("SO", {}), Node("moveUpwind", {"d": 0.25}),
                                           Node("wanderDownwind", {})])
    assert not _is_one_step_child(pset, a, b, wrong_value)
