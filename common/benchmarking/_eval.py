"""Evaluation benchmark: tree controllers in the episode kernel.

Thesis Algorithm 6.1 (configs/controllers/alg_6_1.txt), corner starts, 600 s
episodes run as during evolution (until every robot arrives or the limit),
one robot on each thesis environment and 10 robots on meandering.
× real time = simulated seconds / wall seconds, the best of `repeats`
timed repeats (median beside it), one core.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numba
import numpy as np

from common.config import load_environment
from common.controllers import compile_controller, load_named_controller, run_episode
from common.sim import generate_instance, start_poses

__all__ = ["bench_eval"]


def _rate(env: str, robots: int, episodes: int, repeats: int) -> tuple[float, float, float]:
    pset, genome = load_named_controller("alg_6_1")
    ctl = compile_controller(pset, genome)
    config = load_environment(env)
    instances = [generate_instance(config, s) for s in range(10)]
    rng = np.random.default_rng(0)
    poses = [start_poses(config, "corner", e, robots, rng) for e in range(episodes)]
    run_episode(ctl, instances[0], poses[0], 0)  # compile / load the cache
    rates, successes = [], 0
    for _ in range(repeats):
        sim_s, successes = 0.0, 0
        t0 = time.perf_counter()
        for e, p in enumerate(poses):
            res = run_episode(ctl, instances[e % 10], p, e)
            sim_s += res.steps_run * config.dt_s
            successes += res.success_all
        rates.append(sim_s / (time.perf_counter() - t0))
    return max(rates), statistics.median(rates), successes / episodes


def bench_eval(repeats: int = 5, episodes: int = 200) -> dict[str, Any]:
    """× real time of Algorithm 6.1 episodes; keys documented in docs/controllers.md."""
    out: dict[str, Any] = {}
    for env in ("stable", "meandering", "intermittent"):
        best, median, success = _rate(env, 1, episodes, repeats)
        out[f"tree_{env}_x_realtime"] = round(best)
        out[f"tree_{env}_x_realtime_median"] = round(median)
        out[f"tree_{env}_success"] = success
    best, median, success = _rate("meandering", 10, max(20, episodes // 5), repeats)
    out["team10_meandering_x_realtime"] = round(best)
    out["team10_meandering_x_realtime_median"] = round(median)
    out["team10_meandering_success_all"] = success
    out.update({"episodes": episodes, "repeats": repeats, "numba": numba.__version__,
                "numpy": np.__version__})
    return out
