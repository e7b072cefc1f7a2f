"""Gas sensor and anemometer read from a played-back tape (thesis 2.1.1.3).

Instantaneous concentration C_t = Σ_f Q_f/(√(8π³)R_f³)·exp(−d_f²/2R_f²) over the
frame's live filaments (ng/m³); a filament is skipped where its term is below
the config's cutoff (``fil_reach2``), which bounds the error by
n_filaments × cutoff. The sensor low-pass filters it (clipped at the saturation
threshold first when the environment's `sensor.filter_input` is "saturated"),
c_t = α C_t + (1 − α) c_{t−1}, and outputs 0 below the detection threshold
and the saturation threshold above it.
"""

from __future__ import annotations

import math

from numba import njit

from common.sim._tape import PlumeTape, World
from common.sim._wind import interpolate_wind

__all__ = ["anemometer", "concentration_at", "sense", "sensor_output", "sensor_update"]


@njit(cache=True, inline="always")
def concentration_at(tape: PlumeTape, frame: int, x: float, y: float) -> float:
    """Instantaneous concentration (ng/m³) at (x, y) m in the given frame."""
    box = tape.frame_box[frame]
    if x < box[0] or x > box[1] or y < box[2] or y > box[3]:
        return 0.0  # outside every filament's reach
    c = 0.0
    fx = tape.fil_x
    fy = tape.fil_y
    reach2 = tape.fil_reach2
    for k in range(tape.offsets[frame], tape.offsets[frame + 1]):
        dx = x - fx[k]
        dy = y - fy[k]
        d2 = dx * dx + dy * dy
        if d2 < reach2[k]:
            r = tape.fil_r[k]
            c += tape.fil_peak[k] * math.exp(-d2 / (2.0 * r * r))
    return c


@njit(cache=True, inline="always")
def sensor_update(state: float, instantaneous: float, alpha: float) -> float:
    """Low-pass filter of the sensor surface concentration: αC_t + (1 − α)c_{t−1}."""
    return alpha * instantaneous + (1.0 - alpha) * state


@njit(cache=True, inline="always")
def sense(tape: PlumeTape, world: World, frame: int, x: float, y: float,
          state: float) -> tuple[float, bool]:
    """One reading of the gas sensor at (x, y): the filter's new state, and whether the
    robot senses odour (its output is above 0)."""
    c = concentration_at(tape, frame, x, y)
    if world.filter_saturated:
        c = min(c, world.saturation_ngm3)
    state = sensor_update(state, c, world.filter_alpha)
    return state, sensor_output(state, world.detection_ngm3, world.saturation_ngm3) > 0.0


@njit(cache=True, inline="always")
def sensor_output(state: float, detection: float, saturation: float) -> float:
    """Sensor reading: 0 below the detection threshold, clipped at saturation."""
    if state < detection:
        return 0.0
    return min(state, saturation)


@njit(cache=True, inline="always")
def anemometer(tape: PlumeTape, frame: int, x: float, y: float) -> tuple[float, float]:
    """Wind (u, v) m/s at (x, y) in the given frame."""
    return interpolate_wind(tape.wind_u[frame], tape.wind_v[frame], tape.spacing_m, x, y)
