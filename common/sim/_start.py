"""Robots' start poses, drawn uniformly in a start region (thesis 4.1.1.4)."""

from __future__ import annotations

import numpy as np

from common.config import ConfigError, EnvironmentConfig, Rect
from common.sim._generate import make_world
from common.sim._geometry import clearance
from common.sim._tape import World

__all__ = ["start_poses", "start_rect"]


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
