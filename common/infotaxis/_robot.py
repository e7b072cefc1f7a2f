"""Per-robot Infotaxis state inside the episode kernel: map, wind estimate, tables.

Each robot has its own posterior map, one parameter set and one wind
estimate, shared by every `Infotaxis()` node of its tree (thesis 4.4).
- Wind (the model's V and direction): the running vector mean of every
  anemometer reading the robot took since the episode began. The model is a
  time-averaged plume, so it takes the mean wind, not the instantaneous one.
- Map update, in the background every `update_every_steps` steps: one Bayes
  update at the robot's cell with "hit" = odour sensed on any step since
  the previous update, over Δt = update_every_steps·dt (P(miss) =
  exp(−R·Δt)), times P(not found yet) for the robot's own cell.
- Tables (see _map) are rebuilt when the wind estimate has moved past the
  tolerances since they were built (and on first use).
- A move: the neighbouring cell (or the robot's own) with the largest
  expected entropy reduction; the robot drives to that cell's centre.

The buffers are allocated by the caller (the episode kernel allocates
nothing); an empty :class:`InfotaxisBuffers` means "no Infotaxis".
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from common.infotaxis._map import MOVES, bayes_update, build_tables, choose_move
from common.infotaxis._model import (
    N_PARAMS,
    P_CELL,
    P_EVERY,
    P_NOT_FOUND,
    P_TOL_DIR,
    P_TOL_SPEED,
)

__all__ = [
    "W_COLUMNS",
    "InfotaxisBuffers",
    "empty_buffers",
    "grid_shape_cells",
    "infotaxis_goal",
    "infotaxis_observe",
    "make_buffers",
    "robot_cell",
]

# wind / bookkeeping columns
W_SUM_U, W_SUM_V, W_COUNT, W_BUILT_DIR, W_BUILT_SPEED, W_BUILT, W_HIT, W_UPDATES, \
    W_REBUILDS = range(9)
W_COLUMNS = 9


class InfotaxisBuffers(NamedTuple):
    """Every array the Infotaxis part of the episode kernel reads and writes."""

    params: np.ndarray  # float64 [N_PARAMS] (model_vector), or [0] for none
    post: np.ndarray  # float64 [n, ny, nx], each robot's posterior
    tables: np.ndarray  # float64 [n, 3, 2ny − 1, 2nx − 1]
    wind: np.ndarray  # float64 [n, W_COLUMNS]


def grid_shape_cells(width_m: float, height_m: float, cell_m: float) -> tuple[int, int]:
    """(ny, nx) of the map over a width × height arena (at least one cell each way)."""
    return max(1, round(height_m / cell_m)), max(1, round(width_m / cell_m))


def make_buffers(params: np.ndarray, robots: int, width_m: float,
                 height_m: float) -> InfotaxisBuffers:
    """Fresh buffers: uniform prior, no wind seen, tables not built."""
    if params.shape != (N_PARAMS,):
        raise ValueError(f"params must be a model_vector of length {N_PARAMS}")
    ny, nx = grid_shape_cells(width_m, height_m, float(params[P_CELL]))
    post = np.full((robots, ny, nx), 1.0 / (nx * ny))
    return InfotaxisBuffers(np.ascontiguousarray(params, dtype=np.float64), post,
                            np.zeros((robots, 3, 2 * ny - 1, 2 * nx - 1)),
                            np.zeros((robots, W_COLUMNS)))


def empty_buffers() -> InfotaxisBuffers:
    """The buffers of a controller without Infotaxis (the kernel skips all of it)."""
    return InfotaxisBuffers(np.zeros(0), np.zeros((0, 1, 1)), np.zeros((0, 3, 1, 1)),
                            np.zeros((0, W_COLUMNS)))


@njit(cache=True, inline="always")
def robot_cell(params: np.ndarray, post: np.ndarray, x: float, y: float) -> tuple[int, int]:
    """(i, j) of the cell holding (x, y) m, clamped to the grid `post` [ny, nx]."""
    c = params[P_CELL]
    ny, nx = post.shape
    i = min(max(int(math.floor(x / c)), 0), nx - 1)
    j = min(max(int(math.floor(y / c)), 0), ny - 1)
    return i, j


@njit(cache=True, inline="always")
def _ensure_tables(buf: InfotaxisBuffers, r: int) -> None:
    w = buf.wind
    n = max(w[r, W_COUNT], 1.0)
    mu = w[r, W_SUM_U] / n
    mv = w[r, W_SUM_V] / n
    speed = math.sqrt(mu * mu + mv * mv)
    direction = math.atan2(mv, mu)
    if w[r, W_BUILT] != 0.0:
        turn = abs((direction - w[r, W_BUILT_DIR] + math.pi) % (2.0 * math.pi) - math.pi)
        built = w[r, W_BUILT_SPEED]
        if (turn <= buf.params[P_TOL_DIR] or speed < 1e-9) and \
                abs(speed - built) <= buf.params[P_TOL_SPEED] * max(built, 1e-9):
            return
    if speed > 1e-9:
        wx, wy = mu / speed, mv / speed
    else:
        wx, wy = 1.0, 0.0
    build_tables(buf.params, wx, wy, speed, buf.tables[r])
    w[r, W_BUILT] = 1.0
    w[r, W_BUILT_DIR] = direction
    w[r, W_BUILT_SPEED] = speed
    w[r, W_REBUILDS] += 1.0


@njit(cache=True, inline="always")
def infotaxis_observe(buf: InfotaxisBuffers, r: int, step: int, x: float, y: float,
                      wu: float, wv: float, sensing: bool) -> None:
    """Take this step's anemometer reading and odour flag; update the map when due."""
    w = buf.wind
    w[r, W_SUM_U] += wu
    w[r, W_SUM_V] += wv
    w[r, W_COUNT] += 1.0
    if sensing:
        w[r, W_HIT] = 1.0
    every = int(buf.params[P_EVERY])
    if (step + 1) % every == 0:
        _ensure_tables(buf, r)
        i, j = robot_cell(buf.params, buf.post[r], x, y)
        bayes_update(buf.post[r], buf.tables[r], i, j, w[r, W_HIT] != 0.0,
                     buf.params[P_NOT_FOUND])
        w[r, W_HIT] = 0.0
        w[r, W_UPDATES] += 1.0


@njit(cache=True, inline="always")
def infotaxis_goal(buf: InfotaxisBuffers, r: int, x: float, y: float) -> tuple[float, float]:
    """The centre (m) of the cell robot r should drive to next."""
    _ensure_tables(buf, r)
    i, j = robot_cell(buf.params, buf.post[r], x, y)
    m = choose_move(buf.post[r], buf.tables[r], i, j)
    c = buf.params[P_CELL]
    return (i + MOVES[m, 0] + 0.5) * c, (j + MOVES[m, 1] + 0.5) * c
