"""Simulator benchmark: instance generation and playback speed.

Playback is timed on the fixed surge/cast controller, one robot, corner
starts, episodes of the environment's 600 s limit (ending early on success);
× real time = simulated seconds / wall seconds. Each figure is the best of
`repeats` timed repeats (the least noisy estimate on a shared machine, as
timeit does); the median is printed beside it. Single thread: numba kernels
here are not parallel.
"""

from __future__ import annotations

import platform
import statistics
import time
from typing import Any

import numba
import numpy as np

from common.config import load_environment
from common.sim import generate_instance, start_poses, surge_cast_episode

__all__ = ["bench_sim"]


def _time_generation(name: str, n: int) -> tuple[float, float]:
    config = load_environment(name)
    generate_instance(config, 10_000)  # compile / load the numba cache
    times, sizes = [], []
    for seed in range(n):
        t0 = time.perf_counter()
        inst = generate_instance(config, seed)
        times.append(time.perf_counter() - t0)
        sizes.append(inst.nbytes)
    return 1e3 * statistics.mean(times), max(sizes) / 1e6


def _time_playback(name: str, n_instances: int, n_episodes: int, repeats: int) -> dict[str, float]:
    config = load_environment(name)
    instances = [generate_instance(config, s) for s in range(n_instances)]
    rng = np.random.default_rng(0)
    poses = [start_poses(config, "corner", e, 1, rng) for e in range(n_episodes)]
    inst0 = instances[0]
    surge_cast_episode(inst0.tape, inst0.world, poses[0], config.n_steps, False)  # warm
    rates = []
    successes = 0
    for _ in range(repeats):
        sim_s = 0.0
        successes = 0
        t0 = time.perf_counter()
        for e, pose in enumerate(poses):
            inst = instances[e % n_instances]
            success, _, _ = surge_cast_episode(inst.tape, inst.world, pose, config.n_steps, False)
            steps = success[0] if success[0] >= 0 else config.n_steps
            sim_s += steps * config.dt_s
            successes += int(success[0] >= 0)
        rates.append(sim_s / (time.perf_counter() - t0))
    wall_us = 1e6 * config.time_limit_s / max(rates) if rates else 0.0
    return {"best": max(rates), "median": statistics.median(rates),
            "success_rate": successes / n_episodes, "us_per_600s": wall_us}


def bench_sim(repeats: int = 5, episodes: int = 200, instances: int = 10) -> dict[str, Any]:
    """All simulator figures as one dict (keys documented in docs/simulator.md)."""
    gen = {name: _time_generation(name, instances) for name in ("stable", "meandering",
                                                                "intermittent")}
    play = {name: _time_playback(name, instances, episodes, repeats)
            for name in ("stable", "meandering")}
    return {
        "gen_ms": round(max(g[0] for g in gen.values()), 2),
        "instance_mb": round(max(g[1] for g in gen.values()), 3),
        "stable_x_realtime": round(play["stable"]["best"]),
        "meandering_x_realtime": round(play["meandering"]["best"]),
        "stable_x_realtime_median": round(play["stable"]["median"]),
        "meandering_x_realtime_median": round(play["meandering"]["median"]),
        "stable_surge_cast_success": play["stable"]["success_rate"],
        "meandering_surge_cast_success": play["meandering"]["success_rate"],
        "gen_ms_per_env": {k: round(v[0], 2) for k, v in gen.items()},
        "instance_mb_per_env": {k: round(v[1], 3) for k, v in gen.items()},
        "episodes": episodes,
        "repeats": repeats,
        "numba": numba.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "cpu": platform.processor() or platform.machine(),
    }
