"""Wind field of Farrell et al. (2002) on a vertex grid (thesis 2.1.1.1).

Arrays are indexed ``[j, i]`` with ``j`` along y and ``i`` along x; vertex
(i, j) sits at (i·Δg, j·Δg) m. Each update advances

    ∂u/∂t = −u ∂u/∂x − v ∂u/∂y + (Kx/2)(∂²u/∂x² + ∂²u/∂y²)    (same for v)

by forward Euler with central first differences over 2Δg and second
differences over Δg² (the thesis prints 2Δg there, a typo), in sub-steps
small enough for the explicit scheme to be stable, then adds zero-mean
Gaussian noise of std Wv to every vertex once per simulation step.

Boundaries (``wind.boundary``): ``inflow`` (the default, ``BOUNDARY_INFLOW``)
holds the upwind column at the inflow wind and lets the other edges copy
their inner neighbours; ``outflow`` (``BOUNDARY_OUTFLOW``, :func:`outflow_only`)
does the same except that a normal component that would enter the arena
through those edges is held at 0, which the grids where a reversed flow
entering there could run away need (:func:`needs_outflow_edges`: the
meandering and intermittent environments); ``neumann`` lets every edge copy
its inner neighbours.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "BOUNDARY_INFLOW",
    "BOUNDARY_NEUMANN",
    "BOUNDARY_OUTFLOW",
    "grid_shape",
    "interpolate_wind",
    "needs_outflow_edges",
    "outflow_only",
    "stable_substeps",
    "wind_substep",
]

BOUNDARY_INFLOW = 0  # upwind column held at the inflow wind, other edges zero-gradient
BOUNDARY_NEUMANN = 1  # every edge zero-gradient (the mean wind may drift)
BOUNDARY_OUTFLOW = 2  # as BOUNDARY_INFLOW, but no flow enters through the other edges


def grid_shape(width_m: float, height_m: float, spacing_m: float) -> tuple[int, int]:
    """(ny, nx) vertices covering the arena, at least 3 per axis (one interior vertex)."""
    nx = max(3, math.ceil(width_m / spacing_m - 1e-9) + 1)
    ny = max(3, math.ceil(height_m / spacing_m - 1e-9) + 1)
    return ny, nx


def stable_substeps(dt_s: float, spacing_m: float, diffusivity: float, speed_mps: float) -> int:
    """Sub-steps per Δt keeping forward-Euler advection-diffusion stable.

    Diffusion needs κ·h/Δg² ≤ 1/4 in 2D (κ = Kx/2, h the sub-step); central
    advection additionally needs h ≤ 2κ/|w|². Both with a 0.8 safety factor,
    the speed bound taken at 3× the inflow speed to cover noise excursions.
    The thesis's stable environment (Δg 2.8 m, Kx 8, Δt 0.5 s) sits at
    κΔt/Δg² = 0.255, just past the limit, so sub-stepping is not optional.
    """
    kappa = 0.5 * diffusivity
    limits = []
    if kappa > 0:
        limits.append(0.8 * 0.25 * spacing_m**2 / kappa)
        w = 3.0 * max(speed_mps, 0.1)
        limits.append(0.8 * 2.0 * kappa / (w * w))
    if not limits:
        return 1
    return max(1, math.ceil(dt_s / min(limits) - 1e-12))


def needs_outflow_edges(spacing_m: float, diffusivity: float, speed_mps: float) -> bool:
    """Whether the zero-gradient edges must be outflow-only (BOUNDARY_OUTFLOW).

    An edge that copies its inner neighbour lets a reversed flow in with no
    upstream data: the central difference next to it is then ≈ 0 and that
    flow grows as u_t ≈ −u²/(2Δg) against diffusion κu/Δg², so it runs away
    to ±inf once |u| > 2κ/Δg (cell Péclet number 2). That is within reach when
    the speeds the sub-steps are sized for (3× the inflow, stable_substeps)
    exceed 2κ/Δg: the meandering and intermittent environments (0.8 m/s on
    their 10 m grid; 2 of the intermittent validation instances ran away),
    not the stable one (2.9 m/s vs 1.5) or the wind tunnel, whose edges keep
    copying.
    """
    kappa = 0.5 * diffusivity
    return 3.0 * max(speed_mps, 0.1) * spacing_m > 2.0 * kappa


@njit(cache=True, inline="always")
def outflow_only(inner: float, outward: float) -> float:
    """Normal wind component (m/s) at an outflow edge, from its inner vertex.

    `outward` is +1 or −1, the sign of a component leaving the arena there.
    The edge copies the inner value while it leaves the arena (or is zero)
    and holds 0 where it would enter (see :func:`needs_outflow_edges`), so
    where the flow leaves nothing changes.
    """
    return inner if inner * outward >= 0.0 else 0.0


@njit(cache=True)
def _apply_boundary(u: np.ndarray, v: np.ndarray, inflow_u: float, inflow_v: float,
                    boundary: int) -> None:
    ny, nx = u.shape
    outflow = boundary == BOUNDARY_OUTFLOW
    for i in range(nx):  # bottom and top rows copy their inner neighbours
        u[0, i] = u[1, i]
        u[ny - 1, i] = u[ny - 2, i]
        if outflow:  # v leaves downwards at the bottom, upwards at the top
            v[0, i] = outflow_only(v[1, i], -1.0)
            v[ny - 1, i] = outflow_only(v[ny - 2, i], 1.0)
        else:
            v[0, i] = v[1, i]
            v[ny - 1, i] = v[ny - 2, i]
    for j in range(ny):  # downwind column zero-gradient, upwind column inflow or zero-gradient
        u[j, nx - 1] = outflow_only(u[j, nx - 2], 1.0) if outflow else u[j, nx - 2]
        v[j, nx - 1] = v[j, nx - 2]
        if boundary == BOUNDARY_NEUMANN:
            u[j, 0] = u[j, 1]
            v[j, 0] = v[j, 1]
        else:
            u[j, 0] = inflow_u
            v[j, 0] = inflow_v


@njit(cache=True)
def wind_substep(u: np.ndarray, v: np.ndarray, out_u: np.ndarray, out_v: np.ndarray,
                 spacing_m: float, diffusivity: float, h_s: float, inflow_u: float,
                 inflow_v: float, boundary: int) -> None:
    """One forward-Euler sub-step of length h_s from (u, v) into (out_u, out_v)."""
    ny, nx = u.shape
    inv_2g = 1.0 / (2.0 * spacing_m)
    inv_g2 = 1.0 / (spacing_m * spacing_m)
    kappa = 0.5 * diffusivity
    for j in range(1, ny - 1):
        for i in range(1, nx - 1):
            uc = u[j, i]
            vc = v[j, i]
            # ∂/∂x = (f(i+1) − f(i−1)) / 2Δg ;  ∇²f = (f(i±1) + f(j±1) − 4f) / Δg²
            ux = (u[j, i + 1] - u[j, i - 1]) * inv_2g
            uy = (u[j + 1, i] - u[j - 1, i]) * inv_2g
            vx = (v[j, i + 1] - v[j, i - 1]) * inv_2g
            vy = (v[j + 1, i] - v[j - 1, i]) * inv_2g
            lap_u = (u[j, i + 1] + u[j, i - 1] + u[j + 1, i] + u[j - 1, i] - 4.0 * uc) * inv_g2
            lap_v = (v[j, i + 1] + v[j, i - 1] + v[j + 1, i] + v[j - 1, i] - 4.0 * vc) * inv_g2
            out_u[j, i] = uc + h_s * (-uc * ux - vc * uy + kappa * lap_u)
            out_v[j, i] = vc + h_s * (-uc * vx - vc * vy + kappa * lap_v)
    _apply_boundary(out_u, out_v, inflow_u, inflow_v, boundary)


@njit(cache=True, inline="always")
def interpolate_wind(u: np.ndarray, v: np.ndarray, spacing_m: float, x: float,
                     y: float) -> tuple[float, float]:
    """Wind at (x, y): mean of the 4 surrounding vertices weighted by inverse distance."""
    ny, nx = u.shape
    fx = x / spacing_m
    fy = y / spacing_m
    i = min(max(int(math.floor(fx)), 0), nx - 2)
    j = min(max(int(math.floor(fy)), 0), ny - 2)
    su = 0.0
    sv = 0.0
    sw = 0.0
    for dj in range(2):
        for di in range(2):
            dx = x - (i + di) * spacing_m
            dy = y - (j + dj) * spacing_m
            d = math.sqrt(dx * dx + dy * dy)
            if d < 1e-9:
                return float(u[j + dj, i + di]), float(v[j + dj, i + di])
            w = 1.0 / d
            su += w * u[j + dj, i + di]
            sv += w * v[j + dj, i + di]
            sw += w
    return su / sw, sv / sw
