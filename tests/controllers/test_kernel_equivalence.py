"""The numba episode kernel and the plain-Python interpreter give identical trajectories."""

from __future__ import annotations

import numpy as np
import pytest

from common.config import load_environment
from common.controllers._compile import compile_controller
from common.controllers._episode import run_episode
from common.controllers._text import parse_controller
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


# the world-model readings of docs/fidelity.md that change the interpreter's physics
GSLSIM_READINGS = {"sensor.filter_input": "saturated", "sensor.last_detection_s": -51.0,
                   "robot.spiral_turn_deg": 90.0, "robot.turn_rate_radps": 0.3}


@pytest.mark.parametrize(("env", "team", "robots", "start", "readings"), [
    ("stable", False, 1, "corner", {}),
    ("meandering", False, 1, "border", {}),
    ("intermittent", False, 1, "scattered", {}),
    ("meandering", True, 4, "scattered", {}),
    ("stable", True, 3, "border", {}),
    ("stable", False, 1, "corner", GSLSIM_READINGS),
    ("meandering", True, 3, "border", GSLSIM_READINGS),
])
def test_kernel_equals_reference_on_random_trees(env: str, team: bool, robots: int,
                                                 start: str, readings: dict) -> None:
    config = environment(env, **readings) if readings else load_environment(env)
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


RECT = (30.0, 3.0, 33.0, 9.0)  # x_min, y_min, x_max, y_max (m)
CIRCLE = (35.0, 20.0, 1.0)  # x, y, radius (m)
CONTACT_TOL_M = 1e-3  # a blocked step is bisected to within 0.25 m / 2¹² = 6e-5 m


def _surface_distance(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance (m) from robot centres xy [..., 2] to the rectangle's and the circle's
    surfaces; a robot of radius r touches an obstacle at distance r."""
    x, y = xy[..., 0], xy[..., 1]
    dx = np.maximum(np.maximum(RECT[0] - x, 0.0), x - RECT[2])
    dy = np.maximum(np.maximum(RECT[1] - y, 0.0), y - RECT[3])
    return np.hypot(dx, dy), np.hypot(x - CIRCLE[0], y - CIRCLE[1]) - CIRCLE[2]


@pytest.mark.parametrize(("influence_m", "gap_m", "first_step"), [
    (0.6, 0.0005, 0),  # default repulsion: robots start touching and are pushed off
    (0.05, 0.3, 1),  # weak repulsion: robots drive into the obstacles, blocked steps
])
def test_kernel_equals_reference_with_obstacle_contact(influence_m: float, gap_m: float,
                                                       first_step: int) -> None:
    """Robot 0 starts gap_m off the rectangle's east face, robot 1 off the circle's,
    both facing west, upwind (the wind blows along +x), so upwind motions and
    random trees drive them into the obstacles; contact must happen on both at or
    after `first_step` (default repulsion keeps a driving robot ≥ 0.2 m off)."""
    config = environment("stable", **{"robot.obstacle_influence_m": influence_m,
                                      "arena.obstacles": [
        {"kind": "rect", "x_min": RECT[0], "x_max": RECT[2], "y_min": RECT[1],
         "y_max": RECT[3]},
        {"kind": "circle", "x": CIRCLE[0], "y": CIRCLE[1], "radius_m": CIRCLE[2]}]})
    instance = cached_instance(config, 1)
    r = instance.world.robot_radius_m
    pset, trees = _trees(False, 5, seed=9)
    trees = [parse_controller(text, pset) for text in (
        "moveUpwind(d = 1.0)", "wanderUpwind()",
        "if SO() then\n  wanderUpwind()\nelse\n  wanderCrosswind()")] + trees
    closest = np.full((len(trees), 2), np.inf)  # per episode: rectangle, circle
    for k, genome in enumerate(trees):
        f = k / len(trees)
        poses = np.array([[RECT[2] + r + gap_m, 3.5 + 5.0 * f, np.pi],
                          [CIRCLE[0] + CIRCLE[2] + r + gap_m, 19.7 + 0.6 * f, np.pi]])
        got = run_episode(compile_controller(pset, genome), instance, poses, 7 + k,
                          record=True)
        ref_traj, ref_success = ReferenceEpisode(pset, genome, instance, poses, 7 + k,
                                                 False).run()
        assert got.trajectory is not None
        np.testing.assert_array_equal(got.trajectory, ref_traj)
        np.testing.assert_array_equal(got.success_step, ref_success)
        d_rect, d_circle = _surface_distance(got.trajectory[first_step:, :, :2]
                                             .astype(np.float64))
        closest[k] = d_rect[:, 0].min(), d_circle[:, 1].min()
        assert min(d_rect.min(), d_circle.min()) >= r - 1e-5  # never inside one
    assert closest[:, 0].min() <= r + CONTACT_TOL_M, f"no rectangle contact: {closest[:, 0]}"
    assert closest[:, 1].min() <= r + CONTACT_TOL_M, f"no circle contact: {closest[:, 1]}"
    assert (closest <= r + CONTACT_TOL_M).sum() >= len(trees)  # in many episodes
