"""Slow, obviously correct NumPy versions of the simulator's physics kernels.

Used only by tests, to check the numba kernels (ARCHITECTURE.md: keep a
reference for each physics kernel and compare them on small cases).
"""

from __future__ import annotations

import math

import numpy as np


def wind_substep(u: np.ndarray, v: np.ndarray, spacing: float, kx: float, h: float,
                 inflow: tuple[float, float], inflow_boundary: bool,
                 outflow_edges: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Forward Euler of ∂w/∂t = −u ∂w/∂x − v ∂w/∂y + (Kx/2)∇²w on interior vertices.

    Edges copy their inner neighbours; `inflow_boundary` holds the upwind column
    at `inflow`; `outflow_edges` holds at 0 a normal component entering through
    the other edges (BOUNDARY_OUTFLOW)."""

    def ddx(f: np.ndarray) -> np.ndarray:
        return (f[1:-1, 2:] - f[1:-1, :-2]) / (2 * spacing)

    def ddy(f: np.ndarray) -> np.ndarray:
        return (f[2:, 1:-1] - f[:-2, 1:-1]) / (2 * spacing)

    def lap(f: np.ndarray) -> np.ndarray:
        return (f[1:-1, 2:] + f[1:-1, :-2] + f[2:, 1:-1] + f[:-2, 1:-1]
                - 4 * f[1:-1, 1:-1]) / spacing**2

    uc, vc = u[1:-1, 1:-1], v[1:-1, 1:-1]
    new_u, new_v = u.copy(), v.copy()
    new_u[1:-1, 1:-1] = uc + h * (-uc * ddx(u) - vc * ddy(u) + kx / 2 * lap(u))
    new_v[1:-1, 1:-1] = vc + h * (-uc * ddx(v) - vc * ddy(v) + kx / 2 * lap(v))
    for f in (new_u, new_v):
        f[0, :] = f[1, :]
        f[-1, :] = f[-2, :]
        f[:, -1] = f[:, -2]
        f[:, 0] = f[:, 1]
    if outflow_edges:  # a normal component entering the arena is held at 0
        new_u[:, -1] = np.where(new_u[:, -2] >= 0, new_u[:, -2], 0.0)
        new_v[0, :] = np.where(new_v[1, :] <= 0, new_v[1, :], 0.0)
        new_v[-1, :] = np.where(new_v[-2, :] >= 0, new_v[-2, :], 0.0)
        new_v[0, -1], new_v[-1, -1] = new_v[0, -2], new_v[-1, -2]  # corners: v tangential
    if inflow_boundary:
        new_u[:, 0], new_v[:, 0] = inflow
    return new_u, new_v


def interpolate(u: np.ndarray, v: np.ndarray, spacing: float, x: float,
                y: float) -> tuple[float, float]:
    """Inverse-distance mean of the 4 vertices of the cell holding (x, y)."""
    ny, nx = u.shape
    i = min(max(math.floor(x / spacing), 0), nx - 2)
    j = min(max(math.floor(y / spacing), 0), ny - 2)
    corners = [(j + a, i + b) for a in (0, 1) for b in (0, 1)]
    dists = [math.hypot(x - ci * spacing, y - cj * spacing) for cj, ci in corners]
    if min(dists) < 1e-9:
        cj, ci = corners[int(np.argmin(dists))]
        return float(u[cj, ci]), float(v[cj, ci])
    w = np.array([1 / d for d in dists])
    uu = np.array([u[c] for c in corners])
    vv = np.array([v[c] for c in corners])
    return float(w @ uu / w.sum()), float(w @ vv / w.sum())


def filament_step(x: np.ndarray, y: np.ndarray, r2: np.ndarray, u: np.ndarray, v: np.ndarray,
                  spacing: float, dt: float, gamma: float, frac: float, dir_noise: float,
                  noise: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Advect each filament by the interpolated wind (+ noise) and grow R² by γ·dt."""
    nx_, ny_ = x.copy(), y.copy()
    for k in range(len(x)):
        wu, wv = interpolate(u, v, spacing, x[k], y[k])
        a = dir_noise * noise[k, 2]
        wu, wv = math.cos(a) * wu - math.sin(a) * wv, math.sin(a) * wu + math.cos(a) * wv
        speed = math.hypot(wu, wv)
        nx_[k] = x[k] + (wu + frac * speed * noise[k, 0]) * dt
        ny_[k] = y[k] + (wv + frac * speed * noise[k, 1]) * dt
    return nx_, ny_, r2 + gamma * dt


def concentration(fx: np.ndarray, fy: np.ndarray, fr: np.ndarray, q: np.ndarray, x: float,
                  y: float) -> float:
    """Σ Q/(√(8π³)R³)·exp(−d²/2R²) over all filaments, no cut-off (ng/m³)."""
    d2 = (fx - x) ** 2 + (fy - y) ** 2
    return float(np.sum(q / (math.sqrt(8 * math.pi**3) * fr**3) * np.exp(-d2 / (2 * fr**2))))


def polar_noise(u: np.ndarray, v: np.ndarray, turn: np.ndarray,
                dspeed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The wind turned by `turn` rad and its speed changed by `dspeed` m/s, per vertex."""
    speed = np.hypot(u, v) + dspeed
    angle = np.arctan2(v, u) + turn
    return speed * np.cos(angle), speed * np.sin(angle)
