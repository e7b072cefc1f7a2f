"""Slow, obviously-correct NumPy Infotaxis: the model, the Bayes update, the move choice.

Nothing here uses the kernels' displacement tables or the entropy identity
of common/infotaxis/_map.py: likelihoods come straight from eq. 2.21 at cell
centres and every hypothetical posterior is built and its entropy summed.
"""

from __future__ import annotations

import numpy as np

FLOOR = 1e-12
MOVES = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1), (0, 0)]


def rate_map(shape: tuple[int, int], cell: float, ci: int, cj: int, wind: tuple[float, float],
             df: float, rate: float, tau: float, a: float) -> np.ndarray:
    """R(r | r0) for the robot at the centre of cell (ci, cj), every source cell r0."""
    ny, nx = shape
    u, v = wind
    speed = float(np.hypot(u, v))
    wx, wy = (u / speed, v / speed) if speed > 1e-9 else (1.0, 0.0)
    jj, ii = np.mgrid[0:ny, 0:nx]
    dx = (ci - ii) * cell
    dy = (cj - jj) * cell
    d = np.maximum(np.hypot(dx, dy), 0.5 * cell)
    lam = np.sqrt(df * tau / (1 + speed**2 * tau / (4 * df)))
    s = dx * wx + dy * wy  # downwind displacement of the robot from the source
    return a * rate / d * np.exp(-d / lam) * np.exp(s * speed / (2 * df))


def likelihood(post_shape: tuple[int, int], cell: float, ci: int, cj: int, hit: bool,
               dt: float, wind: tuple[float, float], model: tuple[float, float, float, float]
               ) -> np.ndarray:
    p_miss = np.exp(-rate_map(post_shape, cell, ci, cj, wind, *model) * dt)
    return -np.expm1(-rate_map(post_shape, cell, ci, cj, wind, *model) * dt) if hit else p_miss


def update(post: np.ndarray, cell: float, ci: int, cj: int, hit: bool, dt: float,
           wind: tuple[float, float], model: tuple[float, float, float, float],
           not_found: float) -> np.ndarray:
    """Bayes: posterior ∝ prior × P(outcome, not found yet | source cell).

    P(hit) via expm1 (exact for tiny rates); the robot's own cell also has
    the factor `not_found`; no cell ends below FLOOR.
    """
    lik = likelihood(post.shape, cell, ci, cj, hit, dt, wind, model)
    lik[cj, ci] *= not_found
    new = post * lik
    return np.maximum(new / new.sum(), FLOOR)


def entropy(p: np.ndarray) -> float:
    q = p[p > 0]
    return float(-(q * np.log(q)).sum())


def expected_entropy(post: np.ndarray, cell: float, ti: int, tj: int, dt: float,
                     wind: tuple[float, float], model: tuple[float, float, float, float]
                     ) -> float:
    """E[S after moving to (ti, tj)]: found (S = 0), or a miss, or a hit there."""
    found = post[tj, ti]
    rest = post.copy()
    rest[tj, ti] = 0.0
    out = 0.0
    for hit in (False, True):
        joint = rest * likelihood(post.shape, cell, ti, tj, hit, dt, wind, model)
        p_outcome = joint.sum()
        if p_outcome > 0:
            out += p_outcome * entropy(joint / p_outcome)
    return found * 0.0 + out


def gains(post: np.ndarray, cell: float, ci: int, cj: int, dt: float,
          wind: tuple[float, float], model: tuple[float, float, float, float]
          ) -> list[float | None]:
    """Expected entropy reduction of each of the 9 moves (None when it leaves the grid)."""
    ny, nx = post.shape
    s = entropy(post)
    out: list[float | None] = []
    for di, dj in MOVES:
        ti, tj = ci + di, cj + dj
        if 0 <= ti < nx and 0 <= tj < ny:
            out.append(s - expected_entropy(post, cell, ti, tj, dt, wind, model))
        else:
            out.append(None)
    return out


def choose(post: np.ndarray, cell: float, ci: int, cj: int, dt: float,
           wind: tuple[float, float], model: tuple[float, float, float, float]) -> int:
    g = gains(post, cell, ci, cj, dt, wind, model)
    return max(range(len(g)), key=lambda k: (g[k] is not None, g[k] or 0.0, -k))
