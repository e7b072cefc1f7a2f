"""IDB's fitness (thesis 4.3): how well the model reproduces the instance's binary plume.

Target: the instance's time-averaged binary plume, the fraction of frames in
which each cell centre's concentration reaches the detection threshold
(`common.sim.plume_maps`, cells of the model's size). Model: the probability
of a hit within one simulation step, 1 − exp(−R(r | r0)·dt), with r0 the
instance's true source(s) (rates add) and V and the direction the tape's
wind averaged over every frame and vertex — IDB assumes complete knowledge
of the environment. Fitness = RMSE over all cells (minimised).
"""

from __future__ import annotations

import numpy as np

from common.infotaxis._model import PlumeModel
from common.sim import EnvironmentInstance, plume_maps

__all__ = ["expected_detection_map", "idb_rmse", "mean_wind"]


def mean_wind(instance: EnvironmentInstance) -> tuple[float, float]:
    """(u, v) m/s averaged over every frame and wind vertex of the tape."""
    return float(instance.tape.wind_u.mean()), float(instance.tape.wind_v.mean())


def expected_detection_map(model: PlumeModel, sources: np.ndarray, shape: tuple[int, int],
                           wind: tuple[float, float], dt_s: float) -> np.ndarray:
    """P(hit within dt_s) [ny, nx] at the cell centres for sources [k, 2] m."""
    ny, nx = shape
    c = model.cell_m
    speed = float(np.hypot(*wind))
    wx, wy = (wind[0] / speed, wind[1] / speed) if speed > 1e-9 else (1.0, 0.0)
    lam = np.sqrt(model.df_m2ps * model.tau_s
                  / (1.0 + speed**2 * model.tau_s / (4.0 * model.df_m2ps)))
    yy, xx = np.mgrid[0:ny, 0:nx]
    rate = np.zeros((ny, nx))
    for sx, sy in sources:
        dx = (xx + 0.5) * c - sx
        dy = (yy + 0.5) * c - sy
        d = np.maximum(np.hypot(dx, dy), 0.5 * c)
        s = dx * wx + dy * wy
        rate += (model.sensor_radius_m * model.rate_hz / d
                 * np.exp(-d / lam + s * speed / (2.0 * model.df_m2ps)))
    return -np.expm1(-rate * dt_s)


_TARGETS: dict[tuple[str, int, float], np.ndarray] = {}


def _target(instance: EnvironmentInstance, cell_m: float) -> np.ndarray:
    """The binary plume of an instance, computed once per process."""
    key = (instance.config.model_dump_json(), instance.seed, cell_m)
    if key not in _TARGETS:
        if len(_TARGETS) >= 8:
            _TARGETS.clear()
        _TARGETS[key] = plume_maps(instance.tape, instance.world, cell_m).detection_frequency
    return _TARGETS[key]


def idb_rmse(model: PlumeModel, instance: EnvironmentInstance) -> float:
    """RMSE between the model's expected detection map and the instance's binary plume."""
    target = _target(instance, model.cell_m)
    pred = expected_detection_map(model, instance.tape.sources, target.shape,
                                  mean_wind(instance), instance.config.dt_s)
    return float(np.sqrt(np.mean((pred - target) ** 2)))
