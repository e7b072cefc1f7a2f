"""Infotaxis's plume model: the mean detection rate R(r | r0) (thesis eq. 2.21-2.22).

    R(r | r0) = a·R / |r − r0| · exp(−|r − r0| / λ) · exp(s·V / (2·Df))
    λ = sqrt(Df·τ / (1 + V²·τ / (4·Df)))

Df is the effective diffusivity (m²/s), R the source's emission rate
(particles/s), τ the particles' lifetime (s), a the sensor radius (m), V the
mean wind speed (m/s) and s = (r − r0)·ŵ the robot's displacement from the
source along the unit vector ŵ the wind blows *towards* (s > 0 downwind).
The thesis writes the last factor exp(−(x − x0)V/(2Df)) for a wind along −x;
in plumeforge the wind blows along +x, so the sign is taken from the wind
direction instead: the modelled plume always extends downwind.

Two numerical choices the thesis leaves open: |r − r0| is clamped to at
least half a cell (the rate diverges at the source), and the two
exponentials are evaluated as one, exp(−d/λ + s·V/(2Df)), whose exponent is
never positive because 1/λ > V/(2Df) and s ≤ d — so nothing overflows even
for Df = 0.01 m²/s.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = [
    "N_PARAMS",
    "P_A",
    "P_CELL",
    "P_DF",
    "P_DT_OBS",
    "P_EVERY",
    "P_NOT_FOUND",
    "P_R",
    "P_TAU",
    "P_TOL_DIR",
    "P_TOL_SPEED",
    "PlumeModel",
    "correlation_length",
    "detection_rate",
    "model_vector",
    "not_found_factor",
]

# layout of the float64 parameter vector the kernels read
(P_DF, P_R, P_TAU, P_A, P_CELL, P_DT_OBS, P_EVERY, P_TOL_DIR, P_TOL_SPEED,
 P_NOT_FOUND) = range(10)
N_PARAMS = 10


class PlumeModel(NamedTuple):
    """Infotaxis's parameters and how its map is run.

    `df_m2ps`, `rate_hz`, `tau_s` are the model's Df, R, τ (what EI and IDB
    evolve); `sensor_radius_m` is a; `cell_m` the grid's cell side;
    `update_every_steps` how many simulation steps one map update covers
    (1 for a pure Infotaxis robot, 4 = 0.5 Hz for GPInfotaxis, thesis 4.4).
    The wind estimate (running mean of the anemometer) rebuilds the model's
    tables when its direction moves by more than `wind_tolerance_rad` or its
    speed by more than the fraction `wind_tolerance_speed`.
    `success_radius_m` (the environment's) sets how much "not found yet" says
    about the robot's own cell, see :func:`not_found_factor`.
    """

    df_m2ps: float
    rate_hz: float
    tau_s: float
    sensor_radius_m: float = 0.1
    cell_m: float = 1.0
    update_every_steps: int = 1
    wind_tolerance_rad: float = 0.02
    wind_tolerance_speed: float = 0.02
    success_radius_m: float = 0.5


def model_vector(model: PlumeModel, dt_s: float) -> np.ndarray:
    """The kernels' float64 [N_PARAMS] form of `model` for simulation steps of `dt_s` s."""
    v = np.zeros(N_PARAMS)
    v[P_DF] = model.df_m2ps
    v[P_R] = model.rate_hz
    v[P_TAU] = model.tau_s
    v[P_A] = model.sensor_radius_m
    v[P_CELL] = model.cell_m
    v[P_DT_OBS] = model.update_every_steps * dt_s
    v[P_EVERY] = model.update_every_steps
    v[P_TOL_DIR] = model.wind_tolerance_rad
    v[P_TOL_SPEED] = model.wind_tolerance_speed
    v[P_NOT_FOUND] = not_found_factor(model.success_radius_m, model.cell_m)
    if min(model.df_m2ps, model.rate_hz, model.tau_s, model.sensor_radius_m,
           model.cell_m) <= 0 or model.update_every_steps < 1:
        raise ValueError(f"Infotaxis parameters must be positive, got {model}")
    return v


def not_found_factor(success_radius_m: float, cell_m: float) -> float:
    """P(source not found | source in the robot's cell), robot at the cell centre.

    The source is found within the success radius: of a cell of side c,
    the disc π·r² around the robot is ruled out, so the cell keeps the
    fraction max(0, 1 − π r²/c²) of its probability (0.215 for r = 0.5 m,
    c = 1 m; 0 when the disc covers the cell). Vergassola's version sets the
    cell to 0, which on 1 m cells would rule out sources the robot missed
    by 0.6 m for good.
    """
    return max(0.0, 1.0 - math.pi * success_radius_m**2 / cell_m**2)


@njit(cache=True, inline="always")
def correlation_length(df: float, tau: float, speed: float) -> float:
    """λ = sqrt(Df·τ / (1 + V²τ/(4Df))) in m (eq. 2.22)."""
    return math.sqrt(df * tau / (1.0 + speed * speed * tau / (4.0 * df)))


@njit(cache=True, inline="always")
def detection_rate(dx: float, dy: float, wx: float, wy: float, speed: float, df: float,
                   rate: float, tau: float, a: float, d_min: float) -> float:
    """Mean hits per second at displacement (dx, dy) m from the source (eq. 2.21).

    (wx, wy) is the unit vector the wind blows towards, `speed` its mean (m/s).
    λ > 0 for a finite speed; λ = 0 (a ZeroDivisionError below) only for an
    infinite one, i.e. a diverged wind, which generate_instance now refuses.
    """
    d = max(math.sqrt(dx * dx + dy * dy), d_min)
    lam = correlation_length(df, tau, speed)
    s = dx * wx + dy * wy
    return a * rate / d * math.exp(-d / lam + s * speed / (2.0 * df))
