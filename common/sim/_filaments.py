"""Odour filaments (thesis 2.1.1.2): emission, advection, growth, death.

A filament is a Gaussian puff holding Q ng; at distance d from its centre it
contributes c = Q / (sqrt(8π³) R³) · exp(−d² / 2R²) ng/m³. It moves with the
interpolated wind plus Gaussian noise (std = `frac` × local wind speed, per
velocity component) and grows by dR = γ/(2R)·dt, which we integrate exactly:
R² grows by γ·dt each step (a forward-Euler step of dR would overshoot R² by
5× on a fresh 0.0316 m filament in one 0.5 s step).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from common.sim._wind import interpolate_wind

__all__ = [
    "PUFF_NORM",
    "advance_filaments",
    "filament_peak",
    "filament_reach2",
    "remove_outside",
]

PUFF_NORM = math.sqrt(8.0 * math.pi**3)  # the √(8π³) of the puff formula


@njit(cache=True)
def advance_filaments(x: np.ndarray, y: np.ndarray, r2: np.ndarray, n: int, u: np.ndarray,
                      v: np.ndarray, spacing_m: float, dt_s: float, gamma_m2ps: float,
                      frac: float, dir_noise_rad: float, noise: np.ndarray) -> None:
    """Move and grow the first n filaments in place; noise[k] holds 3 N(0, 1) draws."""
    for k in range(n):
        wu, wv = interpolate_wind(u, v, spacing_m, x[k], y[k])
        if dir_noise_rad > 0.0:  # rotate the advection direction by N(0, dir_noise)
            a = dir_noise_rad * noise[k, 2]
            ca = math.cos(a)
            sa = math.sin(a)
            wu, wv = ca * wu - sa * wv, sa * wu + ca * wv
        speed = math.sqrt(wu * wu + wv * wv)
        x[k] += (wu + frac * speed * noise[k, 0]) * dt_s
        y[k] += (wv + frac * speed * noise[k, 1]) * dt_s
        r2[k] += gamma_m2ps * dt_s  # R² = R0² + γt, the exact solution of dR = γ/(2R) dt


@njit(cache=True)
def remove_outside(x: np.ndarray, y: np.ndarray, r2: np.ndarray, q: np.ndarray, n: int,
                   width_m: float, height_m: float) -> int:
    """Drop filaments whose centre left the arena, keeping order; returns the new count."""
    w = 0
    for k in range(n):
        if 0.0 <= x[k] <= width_m and 0.0 <= y[k] <= height_m:
            x[w] = x[k]
            y[w] = y[k]
            r2[w] = r2[k]
            q[w] = q[k]
            w += 1
    return w


@njit(cache=True, inline="always")
def filament_peak(q_ng: float, r_m: float) -> float:
    """Peak concentration Q / (√(8π³) R³) in ng/m³ of a filament holding q_ng."""
    return q_ng / (PUFF_NORM * r_m * r_m * r_m)


@njit(cache=True, inline="always")
def filament_reach2(peak_ngm3: float, r2_m2: float, cutoff_ngm3: float) -> float:
    """Squared distance beyond which the filament adds less than cutoff (−1: never more)."""
    if peak_ngm3 <= cutoff_ngm3:
        return -1.0
    return 2.0 * r2_m2 * math.log(peak_ngm3 / cutoff_ngm3)
