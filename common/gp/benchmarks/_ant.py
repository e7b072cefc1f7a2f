"""Artificial ant on a toroidal grid: Santa Fe and Los Altos Hills trails (thesis 3.2.1.2).

The ant starts at row 0, column 0 facing east. ``left``, ``right`` and
``move`` cost one time step each; ``IfFoodAhead`` and ``Progn`` cost
nothing; the tree restarts at the root until the step budget is spent or
every pellet is eaten. Fitness (minimised) = pellets left (Equation 3.11).
The interpreter walks the prefix array with a small stack in numba, so a
population of 500 is scored in milliseconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from importlib import resources

import numpy as np
import numpy.typing as npt
from numba import njit

from common.gp._genome import Genome
from common.gp._kernels import subtree_ends
from common.gp._primitives import PrimitiveSet
from common.gp._sets import ant_primitives

__all__ = ["AntProblem", "ant_trace", "load_trail"]

_TRAILS = {"santa_fe": ("santa_fe_trail.txt", 600), "los_altos": ("los_altos_hills_trail.txt",
                                                                  3000)}
# direction d: 0 east, 1 south, 2 west, 3 north (row grows southwards)
_DR = np.array([0, 1, 0, -1], dtype=np.int64)
_DC = np.array([1, 0, -1, 0], dtype=np.int64)


@cache
def load_trail(name: str) -> npt.NDArray[np.uint8]:
    """The trail grid (1 = pellet) of ``santa_fe`` or ``los_altos``, from package data."""
    if name not in _TRAILS:
        raise ValueError(f"unknown trail {name!r}; allowed: {sorted(_TRAILS)}")
    text = resources.files("common.gp.benchmarks").joinpath("data", _TRAILS[name][0]).read_text()
    rows = [r.strip() for r in text.splitlines() if r.strip()]
    grid = np.array([[int(ch) for ch in r] for r in rows], dtype=np.uint8)
    grid.flags.writeable = False
    return grid


@njit(cache=True)
def _run(sym: npt.NDArray[np.int32], arity: npt.NDArray[np.int32], grid: npt.NDArray[np.uint8],
         max_steps: int, codes: npt.NDArray[np.int64], dr: npt.NDArray[np.int64],
         dc: npt.NDArray[np.int64], trace: npt.NDArray[np.int64]) -> int:
    """Pellets eaten by one program; if ``trace`` has rows, record (row, col, dir) per step."""
    if_food, progn, left, right = codes[0], codes[1], codes[2], codes[3]
    food = grid.copy()
    n_rows, n_cols = food.shape
    total = 0
    for v in food.ravel():
        total += int(v)
    ends = subtree_ends(sym, arity)
    stack = np.empty(sym.shape[0] + 1, dtype=np.int64)
    r = c = d = steps = eaten = 0
    while steps < max_steps and eaten < total:
        top = 1
        stack[0] = 0
        while top > 0 and steps < max_steps and eaten < total:
            top -= 1
            i = stack[top]
            s = sym[i]
            if s == progn:
                stack[top] = ends[i + 1]
                stack[top + 1] = i + 1
                top += 2
            elif s == if_food:
                ahead = food[(r + dr[d]) % n_rows, (c + dc[d]) % n_cols]
                stack[top] = i + 1 if ahead else ends[i + 1]
                top += 1
            else:
                if s == left:
                    d = (d + 3) % 4
                elif s == right:
                    d = (d + 1) % 4
                else:
                    r = (r + dr[d]) % n_rows
                    c = (c + dc[d]) % n_cols
                    if food[r, c]:
                        food[r, c] = 0
                        eaten += 1
                if steps < trace.shape[0]:
                    trace[steps, 0], trace[steps, 1], trace[steps, 2] = r, c, d
                steps += 1
    return eaten


@dataclass(frozen=True)
class AntProblem:
    """Santa Fe (32×32, 89 pellets, 600 steps) or Los Altos Hills (100×100, 157, 3000)."""

    trail: str = "santa_fe"

    @property
    def pset(self) -> PrimitiveSet:
        """The ant primitive set."""
        return ant_primitives()

    @property
    def max_steps(self) -> int:
        """Time-step budget of the trail (Table 3.2)."""
        return _TRAILS[self.trail][1]

    def _codes(self) -> npt.NDArray[np.int64]:
        p = self.pset
        return np.array([p.index(n) for n in ("IfFoodAhead", "Progn", "left", "right")],
                        dtype=np.int64)

    def evaluate(self, genomes: Sequence[Genome]) -> npt.NDArray[np.float64]:
        """Pellets left uneaten by each genome (minimised)."""
        grid = load_trail(self.trail)
        total = int(grid.sum())
        codes, arity = self._codes(), self.pset.arity_array()
        no_trace = np.empty((0, 3), dtype=np.int64)
        return np.array([total - _run(g.sym, arity, grid, self.max_steps, codes, _DR, _DC,
                                      no_trace) for g in genomes], dtype=np.float64)

    def test(self, genome: Genome) -> float | None:
        """No test set for the ant: the trail is the task."""
        return None


def ant_trace(problem: AntProblem, genome: Genome) -> npt.NDArray[np.int64]:
    """(row, col, direction) after every executed step; the ant's full behaviour."""
    trace = np.full((problem.max_steps, 3), -1, dtype=np.int64)
    _run(genome.sym, problem.pset.arity_array(), load_trail(problem.trail), problem.max_steps,
         problem._codes(), _DR, _DC, trace)
    return trace
