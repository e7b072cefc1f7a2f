"""Infotaxis inside the episode kernel: the whole controller and the GP terminal."""

from __future__ import annotations

import numpy as np
import pytest

from common.config import load_environment, load_experiment
from common.controllers import load_named_controller
from common.controllers._compile import (
    ControllerCompileError,
    compile_controller,
    infotaxis_controller,
)
from common.controllers._episode import run_episode
from common.controllers._evaluation import VALIDATION_TAG
from common.controllers._text import parse_controller
from common.evolution import plume_model_of, scenario_of
from common.gp import osl_primitives
from common.infotaxis import PlumeModel
from common.infotaxis._robot import W_COUNT, W_SUM_U, W_SUM_V
from common.sim import cached_instance, episode_start, generate_instance, start_poses

EI_STABLE_CORNER = PlumeModel(0.283, 91.15, 3.83)  # thesis Table 4.15
GPI = osl_primitives(infotaxis=True)


@pytest.fixture(scope="module")
def stable() -> tuple:
    env = load_environment("stable")
    return env, [generate_instance(env, s) for s in range(3)]


def test_infotaxis_robot_finds_stable_sources(stable: tuple) -> None:
    env, instances = stable
    ctl = infotaxis_controller(EI_STABLE_CORNER)
    rng = np.random.default_rng(0)
    found = 0
    for e in range(6):
        res = run_episode(ctl, instances[e % 3], start_poses(env, "corner", e, 1, rng), e)
        assert res.infotaxis is not None
        post = res.infotaxis.post[0]
        assert post.shape == (40, 40)
        assert post.sum() == pytest.approx(1.0, abs=1e-8)
        assert res.infotaxis.wind[0, 7] == res.steps_run + 1  # one update per step
        found += res.success_all
    assert found >= 5


def test_map_updates_every_4_steps_for_gpi(stable: tuple) -> None:
    _, instances = stable
    genome = parse_controller("if SO() then\n  moveUpwind(d = 0.5)\nelse\n  Infotaxis()", GPI)
    ctl = compile_controller(GPI, genome, EI_STABLE_CORNER._replace(update_every_steps=4))
    res = run_episode(ctl, instances[0], np.array([[39.0, 5.0, np.pi]]), 1)
    assert res.infotaxis is not None
    assert res.infotaxis.wind[0, 7] == (res.steps_run + 1) // 4
    assert res.infotaxis.wind[0, 2] == res.steps_run + 1  # wind read every step


def test_infotactic_moves_land_on_cell_centres(stable: tuple) -> None:
    _, instances = stable
    ctl = infotaxis_controller(EI_STABLE_CORNER)
    res = run_episode(ctl, instances[1], np.array([[38.3, 4.1, 0.0]]), 2, record=True)
    assert res.trajectory is not None
    xy = res.trajectory[:, 0, :2].astype(np.float64)
    # after the first move the robot keeps reaching cell centres (k + 0.5 m): a
    # straight 1 m move takes 4 steps of 0.25 m, a diagonal one 6
    n = min(res.steps_run, 200)
    frac = np.abs((xy[4:n] - 0.5) - np.round(xy[4:n] - 0.5)).max(axis=1)
    at_centre = np.flatnonzero(frac < 1e-3)  # float32 trajectory
    assert at_centre.size >= (n - 4) / 6 - 2
    assert np.median(np.diff(at_centre)) <= 6
    step = np.hypot(*np.diff(xy, axis=0).T)
    assert step.max() <= 0.25 + 1e-6  # 0.5 m/s × 0.5 s


def test_infotaxis_needs_parameters() -> None:
    genome = parse_controller("Infotaxis()", GPI)
    with pytest.raises(ControllerCompileError, match="Infotaxis parameters"):
        compile_controller(GPI, genome)
    with pytest.raises(ControllerCompileError, match="positive"):
        compile_controller(GPI, genome, PlumeModel(0.0, 1.0, 1.0))


def test_trees_without_infotaxis_ignore_the_model(stable: tuple) -> None:
    _, instances = stable
    genome = parse_controller("moveUpwind(d = 0.5)", GPI)
    with_model = compile_controller(GPI, genome, EI_STABLE_CORNER)
    assert with_model.infotaxis.size == 0
    a = run_episode(with_model, instances[0], np.array([[39.0, 20.0, 0.0]]), 3)
    b = run_episode(compile_controller(GPI, genome), instances[0],
                    np.array([[39.0, 20.0, 0.0]]), 3)
    assert a.infotaxis is None and a.steps_run == b.steps_run
    np.testing.assert_array_equal(a.final_distance_m, b.final_distance_m)


def test_same_seed_same_infotaxis_episode(stable: tuple) -> None:
    env, instances = stable
    ctl = infotaxis_controller(EI_STABLE_CORNER)
    poses = start_poses(env, "corner", 1, 2, np.random.default_rng(4))
    a = run_episode(ctl, instances[2], poses, 9, record=True)
    b = run_episode(ctl, instances[2], poses, 9, record=True)
    assert a.trajectory is not None and b.trajectory is not None
    np.testing.assert_array_equal(a.trajectory, b.trajectory)
    assert a.infotaxis is not None and b.infotaxis is not None
    np.testing.assert_array_equal(a.infotaxis.post, b.infotaxis.post)


def test_alg_4_7_runs_on_instance_26_of_gpi_intermittent_corner() -> None:
    """Regression: validating thesis Algorithm 4.7 with gpi_intermittent_corner's model
    raised ZeroDivisionError on instance 26 (the 27th validation episode).

    The division was −d/λ in the model's detection rate: λ = 0 because the robot's
    mean wind was +inf, because that instance's wind had run away to ±inf (fixed in
    the simulator's edges, tests/sim/test_physics.py). This runs the episode exactly
    as `validate` does (instance 26, poses and seed from (VALIDATION_TAG, 26)).
    """
    exp = load_experiment("gpi_intermittent_corner")
    pset, genome = load_named_controller("alg_4_7")
    ctl = compile_controller(pset, genome, plume_model_of(exp))
    scenario = scenario_of(exp)
    env = scenario.environment
    instance = cached_instance(env, 26)
    poses, seed = episode_start(env, scenario.start, 26, scenario.robots,
                                (VALIDATION_TAG, 26), instance.world)
    res = run_episode(ctl, instance, poses, seed, stop_on_first=True, record=True)
    assert res.trajectory is not None and res.infotaxis is not None
    assert np.isfinite(res.trajectory).all()
    assert np.isfinite(res.final_distance_m).all() and 0.0 <= res.final_distance_m[0] < 57.0
    wind = res.infotaxis.wind[0]
    assert wind[W_COUNT] == res.steps_run + 1
    mean_speed = np.hypot(wind[W_SUM_U], wind[W_SUM_V]) / wind[W_COUNT]
    assert 0.1 < mean_speed < 3.0  # m/s, the robot's wind estimate (inflow 1 m/s)
    post = res.infotaxis.post[0]
    assert np.isfinite(post).all() and post.sum() == pytest.approx(1.0, abs=1e-6)
