"""The played-back form of an environment instance.

A :class:`PlumeTape` holds, per simulation step ("frame"), the wind on the
vertex grid and only the filaments alive at that step (structure of float32
arrays; frame f's filaments are ``[offsets[f], offsets[f+1])``). It is built
once per (environment config, instance seed) and read by every evaluation.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["NEVER_S", "PlumeTape", "World", "tape_nbytes"]

NEVER_S = -1e30  # the last detection of a robot that never sensed odour


class PlumeTape(NamedTuple):
    """Time-varying part of an instance (numba-compatible named tuple of arrays)."""

    dt_s: float
    spacing_m: float  # wind grid Δg
    wind_u: np.ndarray  # float32 [frames, ny, nx], m/s along +x
    wind_v: np.ndarray  # float32 [frames, ny, nx], m/s along +y
    offsets: np.ndarray  # int32 [frames + 1]
    fil_x: np.ndarray  # float32 [total], m
    fil_y: np.ndarray  # float32 [total], m
    fil_r: np.ndarray  # float32 [total], radius m
    fil_peak: np.ndarray  # float32 [total], Q/(√(8π³)R³) ng/m³
    fil_reach2: np.ndarray  # float32 [total], m², beyond it the filament adds < cutoff
    frame_box: np.ndarray  # float32 [frames, 4]: x_min, x_max, y_min, y_max of all reaches
    sources: np.ndarray  # float64 [n_sources, 2], m


class World(NamedTuple):
    """Static geometry and robot/sensor parameters of an environment (for kernels)."""

    width_m: float
    height_m: float
    rects: np.ndarray  # float64 [n, 4]: x_min, y_min, x_max, y_max
    circles: np.ndarray  # float64 [m, 3]: x, y, radius
    robot_radius_m: float
    max_speed_mps: float
    turn_rate_radps: float  # 0: the robot faces its direction of motion at once
    influence_m: float  # obstacle distance (from the robot's surface) that repels
    laser_beams: int
    laser_range_m: float
    laser_fov_rad: float
    beam_cos: np.ndarray  # float64 [beams]: cos of each beam's angle from the heading
    beam_sin: np.ndarray  # float64 [beams]
    filter_alpha: float
    filter_saturated: bool  # the filter sees the concentration clipped at saturation
    detection_ngm3: float
    saturation_ngm3: float
    last_detection_s: float  # at t = 0; −1e30 when "never"
    success_radius_m: float
    spiral_cos: float  # the turn between a spiral's segments
    spiral_sin: float


def tape_nbytes(tape: PlumeTape) -> int:
    """Bytes held by the tape's arrays."""
    return sum(a.nbytes for a in tape if isinstance(a, np.ndarray))
