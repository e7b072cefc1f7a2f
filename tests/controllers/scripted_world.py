"""Hand-made instances for primitive tests: uniform wind, odour on chosen steps.

A "sensing" frame holds one huge, flat filament (R = 500 m) centred in the
arena, so the concentration is ~1000 ng/m³ everywhere; other frames hold no
filament. With the sensor filter α = 1 the robot senses exactly on those
frames, wherever it is.
"""

from __future__ import annotations

import numpy as np

from common.config import EnvironmentConfig
from common.controllers._compile import compile_controller
from common.controllers._episode import EpisodeResult, run_episode
from common.gp import Node, genome_from_nodes, osl_primitives
from common.sim import EnvironmentInstance, PlumeTape, make_world
from tests.conftest import environment


def scripted_instance(sensing_steps: set[int] | None = None, wind: tuple[float, float] = (1.0, 0.0),
                      source: tuple[float, float] = (-100.0, -100.0), peak: float = 1000.0,
                      **overrides: object) -> EnvironmentInstance:
    """40 × 40 m arena, uniform wind, odour exactly on `sensing_steps` (about `peak`
    ng/m³ everywhere)."""
    config: EnvironmentConfig = environment("stable", **{"sensor.filter_alpha": 1.0,
                                                         **overrides})
    frames = config.n_steps + 1
    on = sorted(s for s in (sensing_steps or set()) if s < frames)
    offsets = np.zeros(frames + 1, dtype=np.int32)
    for f in range(frames):
        offsets[f + 1] = offsets[f] + (1 if f in on else 0)
    n = len(on)
    r = 500.0
    ones = np.ones(n, dtype=np.float32)
    box = np.tile(np.array([-1e9, 1e9, -1e9, 1e9], dtype=np.float32), (frames, 1))
    tape = PlumeTape(
        dt_s=config.dt_s, spacing_m=10.0,
        wind_u=np.full((frames, 5, 5), wind[0], dtype=np.float32),
        wind_v=np.full((frames, 5, 5), wind[1], dtype=np.float32),
        offsets=offsets, fil_x=20 * ones, fil_y=20 * ones, fil_r=r * ones,
        fil_peak=peak * ones, fil_reach2=np.float32(1e12) * ones, frame_box=box,
        sources=np.array([source], dtype=np.float64))
    world = make_world(config)
    return EnvironmentInstance(config, 0, tape, world)


def run_tree(nodes: list[Node], instance: EnvironmentInstance, poses: list[tuple[float, ...]],
             team: bool = False, seed: int = 1, stop_on_first: bool = False) -> EpisodeResult:
    pset = osl_primitives(team=team)
    genome = genome_from_nodes(pset, nodes)
    return run_episode(compile_controller(pset, genome), instance,
                       np.array(poses, dtype=np.float64), seed, stop_on_first, record=True)


def headings(traj: np.ndarray, robot: int = 0) -> np.ndarray:
    d = np.diff(traj[:, robot, :2].astype(np.float64), axis=0)
    return np.arctan2(d[:, 1], d[:, 0])


