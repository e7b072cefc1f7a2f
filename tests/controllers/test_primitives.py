"""Each OSL primitive's semantics, with numbers (docs/controllers.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from common.config import load_environment
from common.controllers._fitness import episode_fitness, fitness_terms
from common.gp import Node
from tests.controllers.scripted_world import run_tree, scripted_instance

UPWIND = math.pi  # wind blows along +x


def _motions(traj: np.ndarray, every: int) -> np.ndarray:
    """Displacements between motion boundaries (x, y)."""
    xy = traj[::every, 0, :2].astype(np.float64)
    return np.diff(xy, axis=0)


def _first_surge(traj: np.ndarray) -> int:
    """First step of a run of 3+ straight-upwind full-speed steps (the moveUpwind(5))."""
    d = np.diff(traj[:, 0, :2].astype(np.float64), axis=0)
    up = (np.abs(d[:, 0] + 0.25) < 1e-6) & (np.abs(d[:, 1]) < 1e-6)
    for k in range(len(up) - 2):
        if up[k] and up[k + 1] and up[k + 2]:
            return k
    return -1


def _angle_to(d: np.ndarray, angle: float) -> np.ndarray:
    a = np.arctan2(d[:, 1], d[:, 0]) - angle
    return np.abs((a + np.pi) % (2 * np.pi) - np.pi)


def test_wander_upwind_moves_half_a_metre_within_45_degrees_of_upwind() -> None:
    inst = scripted_instance()
    res = run_tree([Node("wanderUpwind", {})], inst, [(30.0, 20.0, 0.3)])
    moves = _motions(res.trajectory, 2)[:40]  # 0.5 m at 0.5 m/s: 2 steps per motion
    np.testing.assert_allclose(np.hypot(moves[:, 0], moves[:, 1]), 0.5, atol=1e-5)
    off = _angle_to(moves, UPWIND)
    assert off.max() <= math.pi / 4 + 1e-5
    assert off.std() > 0.1  # the offsets are random, not one fixed angle


def test_wander_downwind_and_crosswind_directions() -> None:
    inst = scripted_instance()
    down = _motions(run_tree([Node("wanderDownwind", {})], inst,
                             [(10.0, 20.0, 0.0)]).trajectory, 2)[:30]
    assert _angle_to(down, 0.0).max() <= math.pi / 4 + 1e-5
    # crosswind keeps its side (heading +y here) until a wall blocks it, then turns back
    res = run_tree([Node("wanderCrosswind", {})], inst, [(20.0, 30.0, math.pi / 2)])
    y = res.trajectory[:, 0, 1]
    cross = _motions(res.trajectory, 2)[:10]
    assert np.all(_angle_to(cross, math.pi / 2) <= math.pi / 4 + 1e-5)
    top = int(np.argmax(y))
    assert y[top] > 39.5 and y[-1] < y[top] - 5  # reached the wall, then went back down
    assert abs(res.trajectory[-1, 0, 0] - 20.0) < 15  # mostly crosswind: little x drift


def test_move_upwind_exact_distance_and_negative_d_goes_downwind() -> None:
    inst = scripted_instance()
    for d, dx in ((1.0, -1.0), (0.25, -0.25), (-0.5, 0.5)):
        res = run_tree([Node("moveUpwind", {"d": d})], inst, [(20.0, 20.0, 0.0)])
        steps = max(1, math.ceil(abs(d) / 0.25))
        xy = res.trajectory[:, 0, :2].astype(np.float64)
        np.testing.assert_allclose(xy[steps] - xy[0], [dx, 0.0], atol=1e-5)
        np.testing.assert_allclose(xy[2 * steps] - xy[0], [2 * dx, 0.0], atol=1e-5)


def test_move_random_follows_the_heading_within_45_degrees() -> None:
    inst = scripted_instance()
    res = run_tree([Node("moveRandom", {"d": 1.0})], inst, [(20.0, 20.0, 1.0)])
    moves = _motions(res.trajectory, 4)[:30]
    np.testing.assert_allclose(np.hypot(moves[:, 0], moves[:, 1]), 1.0, atol=1e-5)
    headings = np.arctan2(moves[:, 1], moves[:, 0])
    turns = np.abs((np.diff(headings) + np.pi) % (2 * np.pi) - np.pi)
    assert turns.max() <= math.pi / 4 + 1e-5
    assert _angle_to(moves[:1], 1.0)[0] <= math.pi / 4 + 1e-5


@pytest.mark.parametrize(("turn_deg", "angles"), [
    (90.0, [0, 90, 180, -90, 0, 90]),  # the default: a rectilinear spiral
    (60.0, [0, 60, 120, 180, -120, -60]),  # robot.spiral_turn_deg: 60, hexagonal loops
])
def test_spiral_segment_lengths_and_turns(turn_deg: float, angles: list[float]) -> None:
    inst = scripted_instance(**{"robot.spiral_turn_deg": turn_deg})
    res = run_tree([Node("spiral", {"dis_inc": 0.25, "iters": 1, "term": "C", "t": 5.0})], inst,
                   [(20.0, 20.0, 0.0)])
    lengths = [0.5, 0.75, 1.0, 1.25, 1.5, 1.75]
    steps = [math.ceil(length / 0.25) for length in lengths]  # 2, 3, 4, 5, 6, 7
    xy = res.trajectory[:, 0, :2].astype(np.float64)
    at = np.cumsum([0, *steps])
    seg = np.diff(xy[at], axis=0)
    np.testing.assert_allclose(np.hypot(seg[:, 0], seg[:, 1]), lengths, atol=1e-5)
    got = np.degrees(np.arctan2(seg[:, 1], seg[:, 0]))
    np.testing.assert_allclose(got, angles, atol=1e-3)
    # then the tree restarts: the next spiral begins at 0.5 m along the last heading
    nxt = xy[at[-1] + 2] - xy[at[-1]]
    last = math.radians(angles[-1])
    np.testing.assert_allclose(nxt, [0.5 * math.cos(last), 0.5 * math.sin(last)], atol=1e-5)


def test_spiral_pl_terminates_at_the_first_boundary_after_t_seconds_without_odour() -> None:
    # odour on steps 0..3 (t = 0..1.5 s), then never; PL(t = 5) holds from t > 6.5 s
    inst = scripted_instance(set(range(4)))
    res = run_tree([Node("Progn", {}),
                    Node("spiral", {"dis_inc": 0.0, "iters": 3, "term": "PL", "t": 5.0}),
                    Node("moveUpwind", {"d": 5.0})], inst, [(20.0, 20.0, math.pi / 2)])
    # segments of 2 steps start at steps 0, 2, ..., 12; at step 14 (7 s) PL holds
    # (starting north, no segment of steps 10-13 runs upwind like the surge)
    assert _first_surge(res.trajectory) == 14
    sense = res.trajectory[:, 0, 2]
    assert sense[:4].all() and not sense[4:].any()


def test_spiral_hso_and_so_halts() -> None:
    # HSO(t = 5): odour at step 9 (4.5 s); the spiral halts at the boundary after it
    inst = scripted_instance({9})
    res = run_tree([Node("Progn", {}),
                    Node("spiral", {"dis_inc": 0.0, "iters": 3, "term": "HSO", "t": 5.0}),
                    Node("moveUpwind", {"d": 5.0})], inst, [(20.0, 20.0, 0.0)])
    assert _first_surge(res.trajectory) == 10  # boundaries at 0, 2, ..., 10: first after 9
    # SO(): a spiral whose condition already holds stands still for one step
    inst = scripted_instance(set(range(0, 1201)))
    res = run_tree([Node("Progn", {}),
                    Node("spiral", {"dis_inc": 0.0, "iters": 1, "term": "SO", "t": 5.0}),
                    Node("moveUpwind", {"d": 0.5})], inst, [(20.0, 20.0, 0.0)])
    x = res.trajectory[:, 0, 0].astype(np.float64)
    np.testing.assert_allclose(np.diff(x[:7]), [0, -0.25, -0.25, 0, -0.25, -0.25], atol=1e-6)


def test_hso_condition_window_is_inclusive() -> None:
    # odour at step 0 only; HSO(t = 2) is true up to t = 2 s (step 4), false after
    inst = scripted_instance({0})
    res = run_tree([Node("HSO", {"t": 2.0}), Node("moveUpwind", {"d": 0.25}),
                    Node("moveUpwind", {"d": -0.25})], inst, [(20.0, 20.0, 0.0)])
    dx = np.diff(res.trajectory[:8, 0, 0].astype(np.float64))
    np.testing.assert_allclose(dx, [-0.25] * 5 + [0.25] * 2, atol=1e-6)


def test_move_towards_without_teammates_in_range_stands_still_one_step() -> None:
    inst = scripted_instance()
    res = run_tree([Node("Progn", {}), Node("moveTowards", {"nt": "all", "d": 0.5, "r": 1.5}),
                    Node("moveUpwind", {"d": 0.25})], inst,
                   [(10.0, 10.0, 0.0), (30.0, 30.0, 0.0)], team=True)
    for r in range(2):
        dx = np.diff(res.trajectory[:6, r, 0].astype(np.float64))
        np.testing.assert_allclose(dx, [0, -0.25, 0, -0.25, 0], atol=1e-6)


def test_move_towards_and_away_use_the_teammates_centre_of_mass() -> None:
    inst = scripted_instance()
    poses = [(20.0, 20.0, 0.0), (22.0, 20.0, 0.0), (20.0, 23.0, 0.0)]
    res = run_tree([Node("moveTowards", {"nt": "all", "d": 0.5, "r": 5.0})], inst, poses,
                   team=True)
    xy = res.trajectory[:, :, :2].astype(np.float64)
    com = np.array([21.0, 21.5])  # of robots 1 and 2, seen by robot 0
    step0 = xy[2, 0] - xy[0, 0]
    np.testing.assert_allclose(step0, 0.5 * (com - xy[0, 0]) / np.linalg.norm(com - xy[0, 0]),
                               atol=1e-5)
    res = run_tree([Node("moveAway", {"nt": "all", "d": 0.5, "r": 5.0})], inst, poses,
                   team=True)
    away = res.trajectory[2, 0, :2].astype(np.float64) - xy[0, 0]
    np.testing.assert_allclose(away, -step0, atol=1e-5)


def test_neighbours_filters_by_sensing_type() -> None:
    inst = scripted_instance(set(range(1201)))  # everyone senses all the time
    tree = [Node("Neighbours", {"nt": "nso", "r": 40.0}), Node("moveUpwind", {"d": 0.25}),
            Node("moveUpwind", {"d": -0.25})]
    res = run_tree(tree, inst, [(20.0, 20.0, 0.0), (25.0, 20.0, 0.0)], team=True)
    assert np.diff(res.trajectory[:3, 0, 0].astype(np.float64)).tolist() == pytest.approx(
        [0.25, 0.25])  # no non-sensing teammate: the else branch, downwind
    tree[0] = Node("Neighbours", {"nt": "so", "r": 40.0})
    res = run_tree(tree, inst, [(20.0, 20.0, 0.0), (25.0, 20.0, 0.0)], team=True)
    assert np.diff(res.trajectory[:3, 0, 0].astype(np.float64)).tolist() == pytest.approx(
        [-0.25, -0.25])


def test_f3_terms_react_to_upwind_crosswind_and_downwind_motion() -> None:
    config = load_environment("stable")
    short = {"time_limit_s": 30.0}  # 15 m at most: no wall in the way
    always = scripted_instance(set(range(1201)), **short)
    never = scripted_instance(**short)
    pose = [(36.0, 20.0, 0.0)]
    up_sensing = fitness_terms(run_tree([Node("moveUpwind", {"d": 0.5})], always, pose),
                               config, "all")
    down_sensing = fitness_terms(run_tree([Node("moveUpwind", {"d": -0.5})], always,
                                          [(4.0, 20.0, 0.0)]), config, "all")
    assert up_sensing["u"] == pytest.approx(0.0, abs=1e-6)  # full-speed upwind: u = 0
    assert down_sensing["u"] == pytest.approx(1.0)
    assert up_sensing["l"] == 1.0 and up_sensing["tp_over_t"] == 0.0  # never lost
    up_lost = fitness_terms(run_tree([Node("moveUpwind", {"d": 0.5})], never, pose), config,
                            "all")
    down_lost = fitness_terms(run_tree([Node("moveUpwind", {"d": -0.5})], never,
                                       [(4.0, 20.0, 0.0)]), config, "all")
    cross_lost = fitness_terms(run_tree([Node("spiral", {"dis_inc": 0.0, "iters": 1,
                                                         "term": "C", "t": 5.0})], never,
                                        [(20.0, 20.0, math.pi / 2)]), config, "all")
    assert up_lost["l"] == pytest.approx(1.0)
    assert down_lost["l"] == pytest.approx(0.5, abs=1e-6)  # (0 + 1) / 2 per step
    assert 0.5 < cross_lost["l"] < 1.0  # hexagon: some crosswind, some downwind
    assert up_lost["tp_over_t"] == pytest.approx(1.0)


def test_d_is_the_farthest_distance_from_the_source_or_the_diagonal() -> None:
    """fitness_distance: the thesis's "maximum possible distance to the chemical source"
    (4.2.1.1) by default; the arena's diagonal on request. Same episode, d/D grows by
    diagonal / farthest = 56.57 / 32.02."""
    far = scripted_instance(set(), source=(15.0, 20.0))
    diag = scripted_instance(set(), source=(15.0, 20.0), fitness_distance="diagonal")
    tree = [Node("moveUpwind", {"d": 0.0})]
    a = fitness_terms(run_tree(tree, far, [(20.0, 20.0, 0.0)]), far.config, "all")
    assert far.config.fitness_distance == "farthest_from_source"
    b = fitness_terms(run_tree(tree, diag, [(20.0, 20.0, 0.0)]), diag.config, "all")
    assert a["d_over_D"] == pytest.approx(5.0 / math.hypot(25.0, 20.0))
    assert b["d_over_D"] == pytest.approx(5.0 / math.hypot(40.0, 40.0))


def test_f1_f2_f3_on_a_found_source() -> None:
    config = load_environment("stable")
    inst = scripted_instance(set(range(1201)), source=(15.0, 20.0))
    res = run_tree([Node("moveUpwind", {"d": 0.5})], inst, [(20.0, 20.0, 0.0)])
    # closer than 0.5 m (strictly) after 4.75 m upwind: 19 steps = 9.5 s
    assert res.success_step[0] == 19
    # D: the farthest point of the arena from the source at (15, 20) is the corner (40, 0)
    assert res.max_distance_m == pytest.approx(math.hypot(25.0, 20.0))
    d = float(res.final_distance_m[0]) / math.hypot(25.0, 20.0)
    assert episode_fitness(res, "F1", config) == pytest.approx(d + 9.5 / 600)
    assert episode_fitness(res, "F2", config) == pytest.approx(d + 9.5 / 600)  # t_p = 0
    k = fitness_terms(res, config, "all")
    assert episode_fitness(res, "F3", config) == pytest.approx(d + 9.5 / 600 + k["u"] + k["l"])
    assert k["u"] == pytest.approx(0.0, abs=1e-9) and k["l"] == 1.0


@pytest.mark.parametrize(("filter_input", "memory_steps"), [("raw", 16), ("saturated", 5)])
def test_a_filter_of_the_raw_concentration_remembers_a_strong_plume(filter_input: str,
                                                                    memory_steps: int) -> None:
    """Odour of 10⁶ ng/m³ on steps 0..9, α = 0.5: the raw filter's state halves from 10⁶
    and stays above D_t = 10 for 16 steps after the plume (10⁶ / 2¹⁷ < 10); clipped at S_t =
    500 first, it starts from 500 and stays above 10 for 5 (500 / 2⁶ < 10)."""
    inst = scripted_instance(set(range(10)), peak=1e6, **{"sensor.filter_alpha": 0.5,
                                                           "sensor.filter_input": filter_input})
    res = run_tree([Node("moveUpwind", {"d": 0.0})], inst, [(20.0, 20.0, 0.0)])
    sensing = res.trajectory[:, 0, 2]
    assert sensing[:10].all()
    assert int(sensing[10:].sum()) == memory_steps and not sensing[10 + memory_steps:].any()


@pytest.mark.parametrize(("last_detection_s", "upwind_steps"), [(None, 0), (-51.0, 19)])
def test_hso_before_the_first_detection(last_detection_s: float | None,
                                        upwind_steps: int) -> None:
    """No odour ever. `if HSO(t = 60) then moveUpwind else moveDownwind`: a robot that never
    sensed odour moves downwind throughout (the thesis's reading, 6.2); with the last
    detection at −51 s, HSO(60) holds up to t = 9 s, so the 19 steps 0..18 go upwind."""
    inst = scripted_instance(set(), **{"sensor.last_detection_s": last_detection_s})
    res = run_tree([Node("HSO", {"t": 60.0}), Node("moveUpwind", {"d": 0.25}),
                    Node("moveUpwind", {"d": -0.25})], inst, [(20.0, 20.0, 0.0)])
    dx = np.diff(res.trajectory[:40, 0, 0].astype(np.float64))
    assert int((dx < 0).sum()) == upwind_steps  # the wind blows along +x: upwind is −x
    assert int((dx > 0).sum()) == 39 - upwind_steps
