"""Benchmarks: ant and regression kernels against slow references; datasets."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.gp import Genome, Node, ant_primitives, genome_from_nodes, genome_nodes
from common.gp.benchmarks import AntProblem, RegressionProblem, load_trail, predict
from tests.gp.gp_strategies import PSETS, trees

ANT = ant_primitives()


def _reference_ant(g: Genome, trail: str, max_steps: int) -> int:
    """Pellets left, by a recursive interpreter (the obviously-correct version)."""
    grid = load_trail(trail).copy()
    rows, cols = grid.shape
    names = [n.symbol for n in genome_nodes(ANT, g)]
    pos = 0

    def parse() -> tuple[str, list]:
        nonlocal pos
        name = names[pos]
        pos += 1
        return name, [parse() for _ in range(2 if name in ("Progn", "IfFoodAhead") else 0)]

    tree = parse()
    st_ = {"r": 0, "c": 0, "d": 0, "steps": 0}
    dr, dc = [0, 1, 0, -1], [1, 0, -1, 0]
    total = int(grid.sum())

    def run(node: tuple[str, list]) -> None:
        if st_["steps"] >= max_steps or grid.sum() == 0:
            return
        name, ch = node
        r, c, d = st_["r"], st_["c"], st_["d"]
        if name == "Progn":
            run(ch[0])
            run(ch[1])
        elif name == "IfFoodAhead":
            run(ch[0] if grid[(r + dr[d]) % rows, (c + dc[d]) % cols] else ch[1])
        else:
            if name == "left":
                st_["d"] = (d + 3) % 4
            elif name == "right":
                st_["d"] = (d + 1) % 4
            else:
                st_["r"], st_["c"] = (r + dr[d]) % rows, (c + dc[d]) % cols
                grid[st_["r"], st_["c"]] = 0
            st_["steps"] += 1

    while st_["steps"] < max_steps and grid.sum() > 0:
        run(tree)
    assert total == int(load_trail(trail).sum())
    return int(grid.sum())


def test_trails_have_the_documented_pellets() -> None:
    assert load_trail("santa_fe").shape == (32, 32) and load_trail("santa_fe").sum() == 89
    assert load_trail("los_altos").shape == (100, 100)
    assert load_trail("los_altos").sum() == 157


def test_moving_straight_eats_row_zero() -> None:
    # row 0 of Santa Fe is 0111 0...: "move" forever eats exactly 3 pellets
    g = genome_from_nodes(ANT, [Node("Progn", {}), Node("move", {}), Node("move", {})])
    assert AntProblem("santa_fe").evaluate([g])[0] == 86.0


@settings(max_examples=40, deadline=None)
@given(data=st.data(), trail=st.sampled_from(["santa_fe", "los_altos"]))
def test_ant_kernel_matches_reference(data: st.DataObject, trail: str) -> None:
    g = data.draw(trees(ANT))
    problem = AntProblem(trail)
    assert problem.evaluate([g])[0] == _reference_ant(g, trail, problem.max_steps)


def _exp(v: float) -> float:
    try:
        return math.exp(v)
    except OverflowError:
        return math.inf


def _libm(f: Callable[[float], float], a: np.ndarray) -> np.ndarray:
    out = []
    for v in a:
        try:
            out.append(f(v))
        except ValueError:  # sin(±inf), cos(±inf): NaN, as in the kernel
            out.append(math.nan)
    return np.array(out)


def _reference_predict(names: list[Node], x: np.ndarray) -> np.ndarray:
    pos = 0

    def ev() -> np.ndarray:
        nonlocal pos
        node = names[pos]
        pos += 1
        s = node.symbol
        if s in ("x", "y"):
            return x[:, 0 if s == "x" else 1].copy()
        if s == "const":
            return np.full(x.shape[0], float(node.params["value"]))
        a, b = ev(), ev()
        with np.errstate(all="ignore"):
            return {
                "add": lambda: a + b, "sub": lambda: a - b, "mul": lambda: a * b,
                "div": lambda: np.where(b == 0, 1.0, a / np.where(b == 0, 1.0, b)),
                # scalar libm, as the kernel uses (numpy's SIMD sin may differ by an ulp)
                "sin": lambda: _libm(math.sin, a), "cos": lambda: _libm(math.cos, a),
                "exp": lambda: _libm(_exp, a),
                "lnmod": lambda: _libm(lambda v: 0.0 if v == 0 else math.log(abs(v)), a),
            }[s]()

    return ev()


@settings(max_examples=60, deadline=None)
@given(data=st.data(), name=st.sampled_from(["regression1", "regression2"]))
def test_regression_kernel_matches_reference(data: st.DataObject, name: str) -> None:
    pset = PSETS[name]
    g = data.draw(trees(pset))
    x = np.random.default_rng(1).uniform(-5, 5, size=(30, 2))[:, : int(name[-1])]
    with np.errstate(all="ignore"):
        np.testing.assert_allclose(predict(pset, g, x), _reference_predict(
            genome_nodes(pset, g), x), rtol=1e-12, atol=0)


def test_protected_division_and_lnmod() -> None:
    pset = PSETS["regression1"]
    g = genome_from_nodes(pset, [Node("add", {}), Node("div", {}), Node("x", {}),
                                 Node("sub", {}), Node("x", {}), Node("x", {}),
                                 Node("lnmod", {}), Node("const", {"value": 0.0}),
                                 Node("x", {})])
    x = np.array([[2.0], [-3.0]])
    np.testing.assert_allclose(predict(pset, g, x), [1.0, 1.0])  # x/0 = 1; ln|0| = 0


def test_exact_koza1_expression_has_zero_error() -> None:
    pset = PSETS["regression1"]
    # x + x·(x + x·(x + x·x)) = x⁴ + x³ + x² + x
    names = ["add", "x", "mul", "x", "add", "x", "mul", "x", "add", "x", "mul", "x", "x"]
    g = genome_from_nodes(pset, [Node(n, {}) for n in names])
    problem = RegressionProblem("koza1", 3)
    assert problem.evaluate([g])[0] == pytest.approx(0.0, abs=1e-24)
    assert problem.test(g) == pytest.approx(0.0, abs=1e-24)


@pytest.mark.parametrize(("name", "lo", "hi", "n_test"), [
    ("koza1", -1, 1, 100), ("koza3", -1, 1, 100), ("paige1", -5, 5, 10000),
    ("keijzer12", -3, 3, 10000)])
def test_datasets_drawn_per_trial(name: str, lo: float, hi: float, n_test: int) -> None:
    a, b = RegressionProblem(name, 1), RegressionProblem(name, 2)
    assert a.x_train.shape[0] == 20
    assert a.x_train.min() >= lo and a.x_train.max() <= hi
    assert not np.array_equal(a.x_train, b.x_train)
    assert np.array_equal(a.x_train, RegressionProblem(name, 1).x_train)
    x_test, y_test = a.test_set()
    assert x_test.shape[0] == n_test and y_test.shape == (n_test,)
    assert x_test.min() == lo and x_test.max() == hi
