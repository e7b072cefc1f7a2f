"""The numba episode kernel and the plain-Python interpreter give identical trajectories."""

from __future__ import annotations

import numpy as np
import pytest

from common.config import load_environment
from common.controllers._compile import compile_controller
from common.controllers._episode import run_episode
from common.gp import node_mutation, osl_primitives, random_tree
from common.sim import cached_instance, start_poses
from tests.conftest import environment
from tests.controllers.reference_interpreter import ReferenceEpisode


def _trees(team: bool, n: int, seed: int):  # type: ignore[no-untyped-def]
    pset = osl_primitives(team=team)
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        g = random_tree(pset, rng, 2 + k % 5, "grow" if k % 2 else "full")
        if k % 3 == 0:  # mutated trees carry out-of-domain values (negative d, odd iters)
            for _ in range(3):
                g = node_mutation(pset, g, rng, "chapter4")
        out.append(g)
    return pset, out


@pytest.mark.parametrize(("env", "team", "robots", "start"), [
    ("stable", False, 1, "corner"),
    ("meandering", False, 1, "border"),
    ("intermittent", False, 1, "scattered"),
    ("meandering", True, 4, "scattered"),
    ("stable", True, 3, "border"),
])
def test_kernel_equals_reference_on_random_trees(env: str, team: bool, robots: int,
                                                 start: str) -> None:
    config = load_environment(env)
    instance = cached_instance(config, 2)
    pset, trees = _trees(team, 12, seed=robots * 100 + len(env))
    rng = np.random.default_rng(5)
    moved = 0
    for k, genome in enumerate(trees):
        poses = start_poses(config, start, k, robots, rng)
        stop_first = bool(k % 2)
        got = run_episode(compile_controller(pset, genome), instance, poses, seed=1000 + k,
                          stop_on_first=stop_first, record=True)
        ref_traj, ref_success = ReferenceEpisode(pset, genome, instance, poses, 1000 + k,
                                                 stop_first).run()
        assert got.trajectory is not None
        np.testing.assert_array_equal(got.trajectory, ref_traj)
        np.testing.assert_array_equal(got.success_step, ref_success)
        moved += int(np.abs(np.diff(ref_traj[:, :, :2], axis=0)).sum() > 1.0)
    assert moved >= 10  # the trees did drive the robots around


def test_kernel_equals_reference_with_obstacles() -> None:
    config = environment("stable", **{"arena.obstacles": [
        {"kind": "rect", "x_min": 30.0, "x_max": 33.0, "y_min": 3.0, "y_max": 9.0},
        {"kind": "circle", "x": 35.0, "y": 20.0, "radius_m": 1.0}]})
    instance = cached_instance(config, 1)
    pset, trees = _trees(False, 6, seed=9)
    rng = np.random.default_rng(2)
    for k, genome in enumerate(trees):
        poses = start_poses(config, "border", k, 2, rng)
        got = run_episode(compile_controller(pset, genome), instance, poses, 7 + k, record=True)
        ref_traj, _ = ReferenceEpisode(pset, genome, instance, poses, 7 + k, False).run()
        np.testing.assert_array_equal(got.trajectory, ref_traj)
