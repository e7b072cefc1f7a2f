"""The posterior map over source cells: model tables, Bayes update, move choice.

Grid: ``nx × ny`` cells of side c covering the arena, cell (i, j) centred at
((i + ½)c, (j + ½)c), uniform prior. Observations and candidate moves are
taken at cell centres (the robot's position is snapped to its cell), so the
detection rate depends only on the displacement robot − source in whole
cells. For one wind estimate the kernels therefore precompute, per
displacement (di, dj) ∈ [−(nx−1), nx−1] × [−(ny−1), ny−1], the three tables

    T_MISS = exp(−R·Δt)                  P(no hit during Δt)
    T_HIT  = 1 − exp(−R·Δt)             P(hit)
    T_G    = T_MISS·log T_MISS + T_HIT·log T_HIT   (minus the hit's entropy)

and the update and the move choice are multiply-adds over the posterior, no
transcendental function per cell. Expected entropy after moving to cell t
(Vergassola 2007; P_t = posterior at t, the chance of finding the source):

    E(t) = P_t·0 + Σ_{h∈{0,1}} A_h·S_h,   A_0 = Σ_{r0≠t} P·T_MISS,  A_1 = 1 − P_t − A_0
         = S + P_t log P_t − C + A_0 log A_0 + A_1 log A_1,  C = Σ_{r0≠t} P·T_G

with S the current entropy and S_h the entropy of the posterior after
outcome h (the source known not to be at t). The move maximising the
expected entropy reduction S − E(t) is the one minimising the bracket; S
itself is never needed. Table index: ``tables[k, dj + ny − 1, di + nx − 1]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from common.infotaxis._model import P_A, P_CELL, P_DF, P_DT_OBS, P_R, P_TAU, detection_rate

__all__ = [
    "MOVES",
    "POSTERIOR_FLOOR",
    "T_G",
    "T_HIT",
    "T_MISS",
    "bayes_update",
    "build_tables",
    "choose_move",
    "expected_entropy_terms",
    "xlogx",
]

T_MISS, T_HIT, T_G = range(3)
# no cell's probability falls below this: a model that mismatches the plume
# (hits all along a real plume's wide tail) would otherwise drive every
# other cell to exactly 0 and freeze the map on one cell for good.
POSTERIOR_FLOOR = 1e-12
# the 9 moves (di, dj) in cells; ties go to the first listed
MOVES = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1],
                  [0, 0]], dtype=np.int64)


@njit(cache=True, inline="always")
def xlogx(p: float) -> float:
    """p·log p with 0·log 0 = 0."""
    return p * math.log(p) if p > 0.0 else 0.0


@njit(cache=True, inline="always")
def build_tables(params: np.ndarray, wx: float, wy: float, speed: float,
                 tables: np.ndarray) -> None:
    """Fill `tables` [3, 2ny−1, 2nx−1] for the wind (unit (wx, wy), `speed` m/s)."""
    c = params[P_CELL]
    dt = params[P_DT_OBS]
    nyy = tables.shape[1]
    nxx = tables.shape[2]
    ny = (nyy + 1) // 2
    nx = (nxx + 1) // 2
    for jj in range(nyy):
        dy = (jj - (ny - 1)) * c
        for ii in range(nxx):
            dx = (ii - (nx - 1)) * c
            x = detection_rate(dx, dy, wx, wy, speed, params[P_DF], params[P_R],
                               params[P_TAU], params[P_A], 0.5 * c) * dt
            miss = math.exp(-x)
            hit = -math.expm1(-x)
            tables[T_MISS, jj, ii] = miss
            tables[T_HIT, jj, ii] = hit
            tables[T_G, jj, ii] = -x * miss + xlogx(hit)


@njit(cache=True, inline="always")
def bayes_update(post: np.ndarray, tables: np.ndarray, ci: int, cj: int, hit: bool,
                 not_found: float) -> bool:
    """Multiply `post` [ny, nx] by the likelihood of the outcome at cell (ci, cj), normalise.

    The likelihood is the hit/miss probability times, for the robot's own
    cell, `not_found` = P(not found yet | source there) (model.not_found_factor).
    An outcome the model gives (numerically) zero probability everywhere is
    ignored (returns False) rather than zeroing the map. Cells are kept
    at ≥ POSTERIOR_FLOOR (so the map sums to 1 within nx·ny·POSTERIOR_FLOOR).
    """
    ny, nx = post.shape
    k = T_HIT if hit else T_MISS
    oj = cj + ny - 1
    oi = ci + nx - 1
    own = tables[k, ny - 1, nx - 1]
    total = post[cj, ci] * own * (not_found - 1.0)
    for j in range(ny):
        row = tables[k, oj - j]
        for i in range(nx):
            total += post[j, i] * row[oi - i]
    if not total > 1e-300:
        return False
    inv = 1.0 / total
    for j in range(ny):
        row = tables[k, oj - j]
        for i in range(nx):
            post[j, i] = max(post[j, i] * row[oi - i] * inv, POSTERIOR_FLOOR)
    post[cj, ci] = max(post[cj, ci] * not_found, POSTERIOR_FLOOR)
    return True


@njit(cache=True, inline="always")
def expected_entropy_terms(post: np.ndarray, tables: np.ndarray, ti: int, tj: int) -> float:
    """E(t) − S for a move to cell (ti, tj): P_t log P_t − C + A_0 log A_0 + A_1 log A_1."""
    ny, nx = post.shape
    oj = tj + ny - 1
    oi = ti + nx - 1
    a0 = 0.0
    cg = 0.0
    for j in range(ny):
        rm = tables[T_MISS, oj - j]
        rg = tables[T_G, oj - j]
        for i in range(nx):
            p = post[j, i]
            a0 += p * rm[oi - i]
            cg += p * rg[oi - i]
    pt = post[tj, ti]
    a0 -= pt * tables[T_MISS, ny - 1, nx - 1]
    cg -= pt * tables[T_G, ny - 1, nx - 1]
    a0 = max(a0, 0.0)
    a1 = max(1.0 - pt - a0, 0.0)
    return xlogx(pt) - cg + xlogx(a0) + xlogx(a1)


@njit(cache=True, inline="always")
def choose_move(post: np.ndarray, tables: np.ndarray, ci: int, cj: int) -> int:
    """Index into MOVES of the move from (ci, cj) with the largest expected entropy drop.

    Moves leaving the grid are not candidates; ties go to the first in MOVES.
    """
    ny, nx = post.shape
    best = MOVES.shape[0] - 1
    best_e = math.inf
    for m in range(MOVES.shape[0]):
        ti = ci + MOVES[m, 0]
        tj = cj + MOVES[m, 1]
        if ti < 0 or tj < 0 or ti >= nx or tj >= ny:
            continue
        e = expected_entropy_terms(post, tables, ti, tj)
        if e < best_e:
            best_e = e
            best = m
    return best
