"""Time-averaged maps of an instance: mean concentration, detection frequency, wind.

These are the thesis's figures 4.1/4.8 quantities and the IDB target (the
instance's time-averaged binary plume). Cells are sampled at their centres.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from common.sim._jit import hot_kernel
from common.sim._sensing import concentration_at
from common.sim._tape import PlumeTape, World

__all__ = ["PlumeMaps", "plume_maps"]


class PlumeMaps(NamedTuple):
    """Maps over a cell grid; arrays are [ny, nx] with row j at y = (j + ½)·cell_m."""

    cell_m: float
    mean_concentration: np.ndarray  # ng/m³, mean over frames of C_t
    detection_frequency: np.ndarray  # fraction of frames with C_t ≥ detection threshold
    mean_wind_u: np.ndarray  # m/s on the wind vertex grid [ny_v, nx_v]
    mean_wind_v: np.ndarray


@hot_kernel
def _accumulate(tape: PlumeTape, threshold: float, cell: float, stride: int,
                mean: np.ndarray, freq: np.ndarray) -> None:
    ny, nx = mean.shape
    n_frames = tape.offsets.shape[0] - 1
    count = 0
    for f in range(0, n_frames, stride):
        count += 1
        for j in range(ny):
            y = (j + 0.5) * cell
            for i in range(nx):
                c = concentration_at(tape, f, (i + 0.5) * cell, y)
                mean[j, i] += c
                if c >= threshold:
                    freq[j, i] += 1.0
    for j in range(ny):
        for i in range(nx):
            mean[j, i] /= count
            freq[j, i] /= count


def plume_maps(tape: PlumeTape, world: World, cell_m: float = 0.5,
               frame_stride: int = 1) -> PlumeMaps:
    """Average every `frame_stride`-th frame on cells of `cell_m` m covering the arena."""
    nx = max(1, round(world.width_m / cell_m))
    ny = max(1, round(world.height_m / cell_m))
    mean = np.zeros((ny, nx))
    freq = np.zeros((ny, nx))
    _accumulate(tape, world.detection_ngm3, cell_m, frame_stride, mean, freq)
    return PlumeMaps(cell_m, mean, freq, tape.wind_u.mean(axis=0), tape.wind_v.mean(axis=0))
