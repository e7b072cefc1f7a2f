"""Robots: kinematics, walls and obstacles, several robots at once."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.config import load_environment
from common.sim import (
    clearance,
    drive_step,
    generate_instance,
    make_world,
    raycast,
    start_poses,
    surge_cast_episode,
)
from tests.conftest import environment

OBSTACLES = [
    {"kind": "rect", "x_min": 30.0, "x_max": 32.0, "y_min": 2.0, "y_max": 12.0},
    {"kind": "rect", "x_min": 20.0, "x_max": 26.0, "y_min": 18.0, "y_max": 19.0},
    {"kind": "circle", "x": 34.0, "y": 25.0, "radius_m": 1.5},
    {"kind": "circle", "x": 36.0, "y": 6.0, "radius_m": 0.7},
]


def _cluttered():
    return environment("stable", **{"arena.obstacles": OBSTACLES})


def test_free_motion_covers_half_a_metre_in_two_steps() -> None:
    world = make_world(load_environment("stable"))
    x, y, hx, hy, arrived = drive_step(world, 20.0, 20.0, 1.0, 0.0, 20.0, 20.5, 0.5)
    assert (x, y, arrived) == (20.0, 20.25, False) and (hx, hy) == (0.0, 1.0)
    x, y, _, _, arrived = drive_step(world, x, y, hx, hy, 20.0, 20.5, 0.5)
    assert (x, y, arrived) == (20.0, 20.5, True)


def test_a_finite_turn_rate_turns_in_place_first() -> None:
    """At 0.3 rad/s (0.15 rad per 0.5 s step) a quarter turn takes ceil(π/2 / 0.15) = 11
    steps, 10 of them in place; then 0.5 m takes 2 more."""
    world = make_world(environment("stable", **{"robot.turn_rate_radps": 0.3}))
    x, y, hx, hy = 20.0, 20.0, 1.0, 0.0
    path = []
    for _ in range(13):
        x, y, hx, hy, arrived = drive_step(world, x, y, hx, hy, 20.0, 20.5, 0.5)
        path.append((x, y, math.atan2(hy, hx), arrived))
    in_place = [p for p in path if (p[0], p[1]) == (20.0, 20.0)]
    assert len(in_place) == 10
    assert in_place[-1][2] == pytest.approx(10 * 0.15)
    assert path[10][:2] == (20.0, 20.25) and path[11][:2] == (20.0, 20.5) and path[11][3]


def test_laser_ranges_walls_rects_and_circles() -> None:
    world = make_world(_cluttered())
    assert math.isclose(raycast(world, 28.0, 7.0, 1.0, 0.0, 10.0), 2.0)  # rect face at x = 30
    assert math.isclose(raycast(world, 34.0, 20.0, 0.0, 1.0, 10.0), 3.5)  # circle at y = 23.5
    assert math.isclose(raycast(world, 39.0, 30.0, 1.0, 0.0, 10.0), 1.0)  # east wall
    assert raycast(world, 10.0, 30.0, 0.0, 1.0, 2.0) == 2.0  # nothing within range
    assert math.isclose(clearance(world, 29.0, 7.0), 1.0)
    assert clearance(world, 31.0, 7.0) < 0  # inside the rectangle


@settings(max_examples=300, deadline=None)
@given(st.floats(0.5, 39.5), st.floats(0.5, 39.5), st.floats(-3.2, 3.2), st.floats(0.1, 5.0))
def test_drive_step_never_enters_obstacles_or_walls(x: float, y: float, angle: float,
                                                    dist: float) -> None:
    world = make_world(_cluttered())
    if clearance(world, x, y) < world.robot_radius_m:
        return
    gx, gy = x + dist * math.cos(angle), y + dist * math.sin(angle)
    for _ in range(12):
        x, y, _, _, arrived = drive_step(world, x, y, 1.0, 0.0, gx, gy, 0.5)
        assert clearance(world, x, y) >= world.robot_radius_m - 1e-12
        if arrived:
            break


def test_many_robots_stay_in_the_free_space_for_whole_episodes() -> None:
    config = _cluttered()
    inst = generate_instance(config, 2)
    world = inst.world
    rng = np.random.default_rng(1)
    checked = 0
    for region in ("corner", "border", "scattered"):
        poses = start_poses(config, region, 0, 10, rng)
        _, _, traj = surge_cast_episode(inst.tape, world, poses, config.n_steps, True)
        xy = traj[:, :, :2].reshape(-1, 2).astype(np.float64)
        margins = np.array([clearance(world, float(px), float(py)) for px, py in xy[::3]])
        assert margins.min() >= world.robot_radius_m - 1e-5  # float32 trajectory storage
        checked += len(margins)
        steps = np.linalg.norm(np.diff(traj[:, :, :2], axis=0), axis=2)
        assert steps.max() <= 0.25 + 1e-5  # never faster than 0.5 m/s × 0.5 s
    assert checked > 10_000


def test_surge_cast_finds_the_stable_source_from_border_starts_often() -> None:
    """A sanity check that sensing, wind and motion fit together, in the wide plume of the
    SI reading (scale 1): in the calibrated world's narrow one, this simple surge-cast finds
    the source for 3 of the 20 robots."""
    config = environment("stable", **{"sensor.concentration_scale": 1.0})
    found = 0
    for seed in range(5):
        inst = generate_instance(config, seed)
        poses = start_poses(config, "border", seed, 4, np.random.default_rng(seed))
        success, final, _ = surge_cast_episode(inst.tape, inst.world, poses, config.n_steps,
                                               False)
        found += int((success >= 0).sum())
        for r in np.flatnonzero(success >= 0):
            assert np.hypot(*(final[r, :2] - inst.tape.sources[0])) < 0.5
    assert found >= 10  # of 20
