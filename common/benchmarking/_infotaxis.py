"""Infotaxis benchmark: µs per Infotaxis step on a 40×40 grid, × real time of episodes.

`step_us`: one Infotaxis control step = one Bayes update + one choice among
the 9 moves, on a 40×40 map (1 m cells, the thesis arena) whose posterior
has already taken 200 observations; the best of `repeats` timed runs of
`steps` steps, one core (OTTO, a public implementation, takes 2.5–6 ms).
`table_build_us`: rebuilding the model tables after the wind estimate moved
(rare: see docs/infotaxis.md; `episode_table_rebuilds` counts them).
`episode_stable_x_realtime`: 600 s episodes of an Infotaxis robot (thesis
Table 4.15 EI stable/corner parameters, map updated every step) on stable
instances from corner starts, simulated s / wall s, best of `repeats`.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numba
import numpy as np
from numba import njit

from common.config import load_environment
from common.controllers import infotaxis_controller, run_episode
from common.infotaxis import (
    PlumeModel,
    bayes_update,
    build_tables,
    choose_move,
    model_vector,
    synthetic_searches,
)
from common.sim import generate_instance, hot_kernel, start_poses

__all__ = ["EI_STABLE_CORNER", "bench_infotaxis"]

EI_STABLE_CORNER = PlumeModel(0.2832, 91.15, 3.833)  # thesis Table 4.15


@hot_kernel
def _steps(post: np.ndarray, tables: np.ndarray, cells: np.ndarray, hits: np.ndarray,
           not_found: float) -> int:
    total = 0
    for k in range(cells.shape[0]):
        bayes_update(post, tables, cells[k, 0], cells[k, 1], hits[k], not_found)
        total += choose_move(post, tables, cells[k, 0], cells[k, 1])
    return total


@njit(cache=True)
def _builds(params: np.ndarray, tables: np.ndarray, n: int) -> float:
    s = 0.0
    for k in range(n):
        build_tables(params, np.cos(0.001 * k), np.sin(0.001 * k), 0.5, tables)
        s += tables[0, 0, 0]
    return s


def _step_us(steps: int, repeats: int) -> tuple[float, float, float]:
    params = model_vector(EI_STABLE_CORNER, 0.5)
    tables = np.zeros((3, 79, 79))
    build_tables(params, 1.0, 0.0, 0.5, tables)
    rng = np.random.default_rng(0)
    cells = np.stack([rng.integers(20, 40, steps + 200), rng.integers(10, 30, steps + 200)], 1)
    hits = rng.random(steps + 200) < 0.3
    base = np.full((40, 40), 1.0 / 1600)
    _steps(base, tables, cells[:200], hits[:200], 0.215)  # warm: a used map
    times = []
    for _ in range(repeats):
        post = base.copy()
        t0 = time.perf_counter()
        _steps(post, tables, cells[200:], hits[200:], 0.215)
        times.append((time.perf_counter() - t0) / steps * 1e6)
    _builds(params, tables, 2)
    t0 = time.perf_counter()
    _builds(params, tables, 50)
    return min(times), statistics.median(times), (time.perf_counter() - t0) / 50 * 1e6


def _episodes(episodes: int, repeats: int) -> tuple[float, float, float, float]:
    config = load_environment("stable")
    instances = [generate_instance(config, s) for s in range(5)]
    ctl = infotaxis_controller(EI_STABLE_CORNER._replace(
        success_radius_m=config.success_radius_m))
    rng = np.random.default_rng(0)
    poses = [start_poses(config, "corner", e, 1, rng) for e in range(episodes)]
    run_episode(ctl, instances[0], poses[0], 0)
    rates, successes, rebuilds = [], 0, 0.0
    for _ in range(repeats):
        sim_s, successes, rebuilds = 0.0, 0, 0.0
        t0 = time.perf_counter()
        for e, p in enumerate(poses):
            res = run_episode(ctl, instances[e % 5], p, e)
            sim_s += res.steps_run * config.dt_s
            successes += res.success_all
            assert res.infotaxis is not None
            rebuilds += float(res.infotaxis.wind[0, 8])
        rates.append(sim_s / (time.perf_counter() - t0))
    return max(rates), statistics.median(rates), successes / episodes, rebuilds / episodes


def bench_infotaxis(repeats: int = 5, steps: int = 20_000, episodes: int = 30,
                    synthetic: bool = False) -> dict[str, Any]:
    """The figures of docs/infotaxis.md; `synthetic` adds the sanity check (100 searches)."""
    best, median, build = _step_us(steps, repeats)
    out: dict[str, Any] = {"step_us": round(best, 2), "step_us_median": round(median, 2),
                           "table_build_us": round(build, 1), "grid": "40x40"}
    rate, rate_med, success, rebuilds = _episodes(episodes, repeats)
    out.update({"episode_stable_x_realtime": round(rate), "episode_stable_x_realtime_median":
                round(rate_med), "episode_stable_success": success,
                "episode_table_rebuilds": rebuilds})
    if synthetic:
        true = PlumeModel(1.0, 10.0, 100.0)
        cases = {"true": true, "df_x30": true._replace(df_m2ps=30.0),
                 "narrow": true._replace(df_m2ps=0.1, rate_hz=100.0, tau_s=10.0),
                 "r_div100": true._replace(rate_hz=0.1)}
        for name, model in cases.items():
            res = synthetic_searches(true, model, searches=100, seed=0)
            out[f"synthetic_{name}_success"] = res.success_rate
            out[f"synthetic_{name}_median_s"] = res.median_time_s
    out.update({"steps": steps, "episodes": episodes, "repeats": repeats,
                "numba": numba.__version__, "numpy": np.__version__})
    return out
