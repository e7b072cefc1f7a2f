"""Symbolic-regression benchmarks: Koza1, Koza3, Paige1, Keijzer12 (thesis 3.2.1.2).

Training sets: 20 points drawn uniformly from the domain per trial (the
thesis also uses 20 random points for Paige1 instead of its 676-point mesh).
Test sets: 100 equally spaced points per variable, a 100 × 100 mesh for the
two-variable functions. Fitness: mean squared error, minimised; a
non-finite MSE (overflowing ``exp``) scores +inf.

Protected operators: ``div`` returns 1 when the denominator is exactly 0;
``lnmod`` is ln|x|, and 0 where x = 0 (the thesis does not say; 0 is the
usual protected value).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from numba import njit

from common.gp._genome import Genome
from common.gp._primitives import PrimitiveSet
from common.gp._sets import regression_primitives

__all__ = ["REGRESSION_TARGETS", "RegressionProblem", "predict"]

FArr = npt.NDArray[np.float64]

_OPS = {"add": 0, "sub": 1, "mul": 2, "div": 3, "sin": 4, "cos": 5, "exp": 6, "lnmod": 7,
        "x": 8, "y": 9, "const": 10}


def _koza1(x: FArr) -> FArr:
    return x[:, 0] ** 4 + x[:, 0] ** 3 + x[:, 0] ** 2 + x[:, 0]


def _koza3(x: FArr) -> FArr:
    return x[:, 0] ** 6 - 2 * x[:, 0] ** 4 + x[:, 0] ** 2


def _paige1(x: FArr) -> FArr:
    # 1/(1 + x^-4) written as x^4 / (1 + x^4): same function, finite at x = 0
    x4, y4 = x[:, 0] ** 4, x[:, 1] ** 4
    return x4 / (1 + x4) + y4 / (1 + y4)


def _keijzer12(x: FArr) -> FArr:
    return x[:, 0] ** 4 - x[:, 0] ** 3 + x[:, 1] ** 2 / 2 - x[:, 1]


# name -> (target, number of variables, domain)
REGRESSION_TARGETS: dict[str, tuple[Callable[[FArr], FArr], int, tuple[float, float]]] = {
    "koza1": (_koza1, 1, (-1.0, 1.0)),
    "koza3": (_koza3, 1, (-1.0, 1.0)),
    "paige1": (_paige1, 2, (-5.0, 5.0)),
    "keijzer12": (_keijzer12, 2, (-3.0, 3.0)),
}


@njit(cache=True)
def _predict(sym: npt.NDArray[np.int32], par: FArr, ops: npt.NDArray[np.int64],
             x: FArr) -> FArr:
    """Evaluate a prefix tree on every row of x, children before parents (reverse scan)."""
    n, m = sym.shape[0], x.shape[0]
    stack = np.empty((n, m))
    top = 0
    for i in range(n - 1, -1, -1):
        op = ops[sym[i]]
        if op >= 8:
            for k in range(m):
                stack[top, k] = x[k, 0] if op == 8 else (x[k, 1] if op == 9 else par[i, 0])
            top += 1
            continue
        top -= 1  # reverse scan: the first child was pushed last (at top), the second below
        for k in range(m):
            a, b = stack[top, k], stack[top - 1, k]
            if op == 0:
                v = a + b
            elif op == 1:
                v = a - b
            elif op == 2:
                v = a * b
            elif op == 3:
                v = 1.0 if b == 0.0 else a / b
            elif op == 4:
                v = np.sin(a)
            elif op == 5:
                v = np.cos(a)
            elif op == 6:
                v = np.exp(a)
            else:
                v = 0.0 if a == 0.0 else np.log(abs(a))
            stack[top - 1, k] = v
    return stack[0].copy()


def _op_table(pset: PrimitiveSet) -> npt.NDArray[np.int64]:
    return np.array([_OPS[s.name] for s in pset.symbols], dtype=np.int64)


def predict(pset: PrimitiveSet, genome: Genome, x: FArr) -> FArr:
    """Output of a regression tree at the rows of ``x`` (n_points × n_vars)."""
    return _predict(genome.sym, genome.par, _op_table(pset), np.ascontiguousarray(x))


def _mse(pred: FArr, y: FArr) -> float:
    with np.errstate(all="ignore"):
        v = float(np.mean((pred - y) ** 2))
    return v if np.isfinite(v) else float("inf")


@dataclass(frozen=True)
class RegressionProblem:
    """One trial's regression task: training data drawn from ``seed``."""

    name: str
    seed: int
    x_train: FArr = field(init=False, repr=False)
    y_train: FArr = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.name not in REGRESSION_TARGETS:
            raise ValueError(f"unknown problem {self.name!r}; allowed: "
                             f"{sorted(REGRESSION_TARGETS)}")
        f, n_vars, (lo, hi) = REGRESSION_TARGETS[self.name]
        rng = np.random.default_rng([self.seed, 0x5EED])  # data stream ≠ engine stream
        x = rng.uniform(lo, hi, size=(20, n_vars))
        object.__setattr__(self, "x_train", x)
        object.__setattr__(self, "y_train", f(x))

    @property
    def pset(self) -> PrimitiveSet:
        """Regression set with this problem's number of variables."""
        return regression_primitives(REGRESSION_TARGETS[self.name][1])

    def test_set(self) -> tuple[FArr, FArr]:
        """100 equally spaced points per variable (a mesh for two variables)."""
        f, n_vars, (lo, hi) = REGRESSION_TARGETS[self.name]
        axis = np.linspace(lo, hi, 100)
        grids = np.meshgrid(*([axis] * n_vars), indexing="ij")
        x = np.stack([g.ravel() for g in grids], axis=1)
        return x, f(x)

    def evaluate(self, genomes: Sequence[Genome]) -> FArr:
        """Training MSE of each genome."""
        ops = _op_table(self.pset)
        return np.array([_mse(_predict(g.sym, g.par, ops, self.x_train), self.y_train)
                         for g in genomes])

    def test(self, genome: Genome) -> float | None:
        """MSE on the test set."""
        x, y = self.test_set()
        return _mse(predict(self.pset, genome, x), y)
