"""The sanity check of the method: Infotaxis in a world made of its own model.

A 40 m × 40 m grid world (the thesis arena, 1 m cells), wind along +x at
V m/s, the source in the thesis's source region, the searcher starting in a
downwind corner (lower on odd searches, upper on even ones). Each decision
the searcher observes a hit with the probability the model gives under the
*true* parameters, updates its map with *its own* parameters, then moves one
cell (or stays); moves take their length at 0.5 m/s (2 s straight, 2.83 s
diagonal, 2 s standing still), one observation covering Δt = 2 s. A search
succeeds when the searcher enters the source cell within the time limit.

With its true parameters Infotaxis must find the source nearly always; with
badly wrong ones it must do measurably worse (issue 5, "Done when").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from common.infotaxis._map import MOVES, T_HIT, bayes_update, build_tables, choose_move
from common.infotaxis._model import P_CELL, PlumeModel, model_vector

__all__ = ["SyntheticResult", "synthetic_searches"]

_SPEED_MPS = 0.5
_OBS_S = 2.0


@dataclass(frozen=True)
class SyntheticResult:
    """Outcome of n synthetic searches."""

    success_rate: float
    median_time_s: float | None  # of the successful searches
    times_s: list[float]  # per search; the time limit for a failure
    searches: int


@njit(cache=True)
def _search(true_tables: np.ndarray, tables: np.ndarray, post: np.ndarray, src_i: int,
            src_j: int, ci: int, cj: int, limit_s: float, cell: float, seed: int) -> float:
    """Seconds to reach the source cell, or −1 when the time runs out."""
    np.random.seed(seed)
    ny, nx = post.shape
    t = 0.0
    while t <= limit_s:
        if ci == src_i and cj == src_j:
            return t
        hit = np.random.random() < true_tables[T_HIT, cj - src_j + ny - 1,
                                               ci - src_i + nx - 1]
        bayes_update(post, tables, ci, cj, hit, 0.0)  # entering the cell finds it
        m = choose_move(post, tables, ci, cj)
        di, dj = MOVES[m, 0], MOVES[m, 1]
        ci += di
        cj += dj
        t += max(math.sqrt(di * di + dj * dj) * cell, cell) / _SPEED_MPS
    return -1.0


def _tables(model: PlumeModel, speed: float, ny: int, nx: int) -> np.ndarray:
    params = model_vector(model._replace(update_every_steps=1), _OBS_S)
    tables = np.zeros((3, 2 * ny - 1, 2 * nx - 1))
    build_tables(params, 1.0, 0.0, speed, tables)
    return tables


def synthetic_searches(true: PlumeModel, model: PlumeModel, searches: int = 100,
                       seed: int = 0, wind_speed_mps: float = 0.5,
                       time_limit_s: float = 600.0) -> SyntheticResult:
    """Run `searches` searches with hits drawn from `true`, the map run with `model`."""
    if true.cell_m != model.cell_m:
        raise ValueError("true and model must share the cell size")
    cell = model.cell_m
    ny = nx = round(40.0 / cell)
    true_t = _tables(true, wind_speed_mps, ny, nx)
    model_t = _tables(model, wind_speed_mps, ny, nx)
    rng = np.random.default_rng(seed)
    times = []
    for k in range(searches):
        sx, sy = rng.uniform(8.0, 14.0), rng.uniform(19.2, 21.2)
        x0 = rng.uniform(38.0, 40.0)
        y0 = rng.uniform(0.0, 10.0) if k % 2 else rng.uniform(30.0, 40.0)
        post = np.full((ny, nx), 1.0 / (nx * ny))
        t = _search(true_t, model_t, post, int(sx // cell), int(sy // cell),
                    min(int(x0 // cell), nx - 1), min(int(y0 // cell), ny - 1),
                    time_limit_s, float(model_vector(model, 1.0)[P_CELL]),
                    int(rng.integers(2**31)))
        times.append(t)
    ok = [t for t in times if t >= 0]
    return SyntheticResult(len(ok) / searches, float(np.median(ok)) if ok else None,
                           [t if t >= 0 else time_limit_s for t in times], searches)
