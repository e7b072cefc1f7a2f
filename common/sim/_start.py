"""Robots' start poses, drawn uniformly in a start region (thesis 4.1.1.4)."""

from __future__ import annotations

import numpy as np

from common.config import ConfigError, EnvironmentConfig, Rect
from common.sim._generate import kernel_seed, make_world
from common.sim._geometry import clearance
from common.sim._tape import World

__all__ = ["episode_start", "start_poses", "start_rect"]


def start_rect(config: EnvironmentConfig, region: str, evaluation: int) -> Rect:
    """The rectangle of `region` for 0-based `evaluation` (regions alternate by parity).

    With the thesis's 1-based numbering, evaluation 1 (odd) uses the first
    rectangle (the lower corner) and evaluation 2 (even) the second.
    """
    try:
        rects = config.start_regions[region]
    except KeyError:
        allowed = ", ".join(sorted(config.start_regions)) or "none defined"
        raise ConfigError(
            f"start region {region!r} is not defined for environment {config.name!r}; "
            f"allowed: {allowed}"
        ) from None
    return rects[evaluation % len(rects)]


def start_poses(config: EnvironmentConfig, region: str, evaluation: int, n_robots: int,
                rng: np.random.Generator, world: World | None = None) -> np.ndarray:
    """float64 [n_robots, 3] (x m, y m, heading rad), clear of walls and obstacles.

    `world` is ``make_world(config)``, given by a caller that has it (an
    instance's): building it is most of the cost of a call.
    """
    rect = start_rect(config, region, evaluation)
    world = make_world(config) if world is None else world
    r = config.robot.radius_m
    x_lo, x_hi = max(rect.x_min, r), min(rect.x_max, config.arena.width_m - r)
    y_lo, y_hi = max(rect.y_min, r), min(rect.y_max, config.arena.height_m - r)
    poses = np.empty((n_robots, 3))
    for k in range(n_robots):
        for _ in range(10_000):
            x, y = rng.uniform(x_lo, x_hi), rng.uniform(y_lo, y_hi)
            if clearance(world, x, y) >= r:
                break
        else:
            raise ConfigError(f"start region {region!r} has no free space for a robot")
        poses[k] = (x, y, rng.uniform(-np.pi, np.pi))
    return poses


def episode_start(config: EnvironmentConfig, region: str, evaluation: int, n_robots: int,
                  seed_parts: tuple[int, ...], world: World | None = None
                  ) -> tuple[np.ndarray, int]:
    """An episode's start poses and its kernel seed, both from one tuple of non-negative
    integers: the poses as :func:`start_poses` draws them with
    ``default_rng(seed_parts)``, the seed as ``derive_seed(*seed_parts)``.

    One SeedSequence serves both (the two derive from the same entropy pool), so an
    episode hashes its seed once instead of twice.
    """
    seq = np.random.SeedSequence([int(p) for p in seed_parts])
    poses = start_poses(config, region, evaluation, n_robots,
                        np.random.Generator(np.random.PCG64(seq)), world)
    return poses, kernel_seed(seq)
