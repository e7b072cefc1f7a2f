"""The episode kernel: N robots sharing one compiled tree controller (thesis 4.2, 5.2).

Semantics (docs/controllers.md has the full table):
- Every step each robot senses (gas low-pass, anemometer); a robot within
  the success radius stops there.
- A robot with no motion running walks its tree from where it left off:
  `SO`, `HSO(t)`, `Neighbours(nt, r)` run their first child when true, else
  the second; `Progn` runs both. The first terminal reached starts a motion;
  the walk resumes after it once the motion ends, and when the tree finishes
  it restarts at the root. Perceptions are read when their node is reached.
- A motion lasts the steps its distance needs at 0.5 m/s (at least one),
  plus those of turning towards it when the robot turns at a finite rate,
  and ends early on arrival. `spiral` runs its segments one after the other and
  checks its termination before each one (before the first one too, so a
  spiral whose condition already holds stands still for one step).
- Teammates are seen as they were at the start of the step, so the robots'
  order never matters.

Randomness comes from `episode_uniform(seed, step, robot, slot)`; slot 0 is
the ±45° offset of a motion, slot 1 the crosswind side on a tie.

Infotaxis (only when the `info` buffers are non-empty, so trees without it
pay one branch per robot-step): every step each robot adds its anemometer
reading and odour flag to its Infotaxis state, whose map is updated every
`update_every_steps` steps (common/infotaxis/_robot.py); `Infotaxis()` is a
motion to the centre of the neighbouring cell (or the robot's own) with the
largest expected entropy reduction.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from common.controllers._compile import CompiledController
from common.controllers._random import episode_uniform
from common.infotaxis import InfotaxisBuffers, infotaxis_goal, infotaxis_observe
from common.sim import (
    PlumeTape,
    World,
    anemometer,
    drive_step,
    goal_steps,
    hot_kernel,
    near_source,
    sense,
)

__all__ = ["F_COLUMNS", "I_COLUMNS", "MOTION_NONE", "run_episode_kernel"]

# float state columns
(X, Y, HX, HY, GAS, LAST_ODOUR, GX, GY, SDX, SDY, DIS_INC, TERM_T, N_SO, N_NSO, UP_S,
 CROSS_S, DOWN_S, UP_N, CROSS_N, DOWN_N, SENSING, CROSS_SIDE) = range(22)
F_COLUMNS = 22
# int state columns
NODE, MOTION, LEFT, SEG, SEG_TOTAL, TERM, SUCCESS, MOTION_OP = range(8)
I_COLUMNS = 8
MOTION_NONE, MOTION_MOVE, MOTION_SPIRAL_RUN, MOTION_SPIRAL_NEXT = range(4)
TERM_C, TERM_SO, TERM_PL, TERM_HSO = range(4)
NT_ALL, NT_SO, NT_NSO = range(3)
_OFFSET = math.pi / 4  # wander / moveRandom offsets are U[−45°, 45°]
_WANDER_M = 0.5
_SPIRAL_FIRST_M = 0.5
_SPIRAL_SEGMENTS = 6


@njit(cache=True, inline="always")
def _teammate_stats(fs: np.ndarray, snap: np.ndarray, r: int, nt: int,
                    radius: float) -> tuple[int, float, float]:
    """Count and centre of mass of the teammates of type nt within radius of robot r."""
    n = snap.shape[0]
    count = 0
    sx = 0.0
    sy = 0.0
    for k in range(n):
        if k == r:
            continue
        if nt == NT_SO and snap[k, 2] == 0.0:
            continue
        if nt == NT_NSO and snap[k, 2] != 0.0:
            continue
        dx = snap[k, 0] - fs[r, X]
        dy = snap[k, 1] - fs[r, Y]
        if dx * dx + dy * dy <= radius * radius:
            count += 1
            sx += snap[k, 0]
            sy += snap[k, 1]
    if count == 0:
        return 0, 0.0, 0.0
    return count, sx / count, sy / count


@njit(cache=True, inline="always")
def _perception(op: int, p: np.ndarray, fs: np.ndarray, snap: np.ndarray, r: int,
                now: float) -> bool:
    if op == 0:  # SO()
        return fs[r, SENSING] != 0.0
    if op == 1:  # HSO(t): odour sensed within the last t s
        return now - fs[r, LAST_ODOUR] <= p[0]
    count, _, _ = _teammate_stats(fs, snap, r, int(p[0]), p[1])  # Neighbours(nt, r)
    return count > 0


@njit(cache=True, inline="always")
def _term_holds(term: int, t: float, fs: np.ndarray, r: int, now: float) -> bool:
    if term == TERM_SO:
        return fs[r, SENSING] != 0.0
    if term == TERM_PL:  # plume lost for longer than t s
        return now - fs[r, LAST_ODOUR] > t
    if term == TERM_HSO:
        return now - fs[r, LAST_ODOUR] <= t
    return False


@njit(cache=True, inline="always")
def _set_goal(fs: np.ndarray, ist: np.ndarray, r: int, dx: float, dy: float, length: float,
              world: World, dt: float) -> None:
    """Goal `length` m along the unit (dx, dy); lasts at least one step, and the steps of
    turning towards it."""
    fs[r, GX] = fs[r, X] + length * dx
    fs[r, GY] = fs[r, Y] + length * dy
    ist[r, LEFT] = goal_steps(world, fs[r, X], fs[r, Y], fs[r, HX], fs[r, HY], fs[r, GX],
                              fs[r, GY], dt)


@njit(cache=True, inline="always")
def _start_terminal(node: int, ctl: CompiledController, fs: np.ndarray, ist: np.ndarray,
                    snap: np.ndarray, r: int, step: int, seed: np.uint64, tape: PlumeTape,
                    world: World, info: InfotaxisBuffers) -> None:
    op = ctl.op[node]
    p = ctl.par[node]
    dt = tape.dt_s
    ist[r, MOTION_OP] = op
    if op == 18:  # Infotaxis(): drive to the chosen cell's centre
        ist[r, MOTION] = MOTION_MOVE
        gx, gy = infotaxis_goal(info, r, fs[r, X], fs[r, Y])
        fs[r, GX] = gx
        fs[r, GY] = gy
        ist[r, LEFT] = goal_steps(world, fs[r, X], fs[r, Y], fs[r, HX], fs[r, HY], gx, gy, dt)
        return
    wu, wv = anemometer(tape, step, fs[r, X], fs[r, Y])
    speed = math.sqrt(wu * wu + wv * wv)
    if speed > 1e-9:
        ux, uy = -wu / speed, -wv / speed  # upwind unit vector
    else:
        ux, uy = fs[r, HX], fs[r, HY]
    ist[r, MOTION] = MOTION_MOVE
    if op == 15:  # spiral(dis_inc, iters, term): segments start in _next_segment
        ist[r, MOTION] = MOTION_SPIRAL_NEXT
        ist[r, SEG] = 0
        ist[r, SEG_TOTAL] = _SPIRAL_SEGMENTS * max(0, int(round(p[1])))
        ist[r, TERM] = int(p[2])
        fs[r, DIS_INC] = p[0]
        fs[r, TERM_T] = p[3]
        fs[r, SDX] = fs[r, HX]
        fs[r, SDY] = fs[r, HY]
        return
    if op == 14:  # moveUpwind(d): straight upwind, downwind for d < 0
        _set_goal(fs, ist, r, ux, uy, p[0], world, dt)
        return
    if op == 16 or op == 17:  # moveTowards / moveAway(nt, d, r)
        count, cx, cy = _teammate_stats(fs, snap, r, int(p[0]), p[2])
        dx = cx - fs[r, X]
        dy = cy - fs[r, Y]
        dist = math.sqrt(dx * dx + dy * dy)
        if count == 0 or dist < 1e-9:
            _set_goal(fs, ist, r, 1.0, 0.0, 0.0, world, dt)  # stand still one step
            return
        sign = 1.0 if op == 16 else -1.0
        _set_goal(fs, ist, r, sign * dx / dist, sign * dy / dist, p[1], world, dt)
        return
    # the random-offset motions: wander*(), moveRandom(d)
    if op == 10:
        bx, by, length = ux, uy, _WANDER_M
    elif op == 12:
        bx, by, length = -ux, -uy, _WANDER_M
    elif op == 11:  # crosswind, on the robot's current casting side
        if fs[r, CROSS_SIDE] == 0.0:  # first time: the side nearer the heading, ties at random
            side = -uy * fs[r, HX] + ux * fs[r, HY]
            tie = abs(side) <= 1e-9 and episode_uniform(seed, step, r, 1) < 0.5
            fs[r, CROSS_SIDE] = -1.0 if side < -1e-9 or tie else 1.0
        bx, by, length = -uy * fs[r, CROSS_SIDE], ux * fs[r, CROSS_SIDE], _WANDER_M
    else:  # moveRandom(d): along the current heading
        bx, by, length = fs[r, HX], fs[r, HY], p[0]
    a = (2.0 * episode_uniform(seed, step, r, 0) - 1.0) * _OFFSET
    ca = math.cos(a)
    sa = math.sin(a)
    _set_goal(fs, ist, r, ca * bx - sa * by, sa * bx + ca * by, length, world, dt)


@njit(cache=True, inline="always")
def _next_segment(fs: np.ndarray, ist: np.ndarray, r: int, now: float, world: World,
                  dt: float) -> bool:
    """Start the spiral's next segment; False when the spiral is over instead."""
    seg = ist[r, SEG]
    if seg >= ist[r, SEG_TOTAL] or _term_holds(ist[r, TERM], fs[r, TERM_T], fs, r, now):
        ist[r, MOTION] = MOTION_NONE
        if seg == 0:  # halted before moving: the robot stands still for one step
            ist[r, MOTION] = MOTION_MOVE
            _set_goal(fs, ist, r, 1.0, 0.0, 0.0, world, dt)
            return True
        return False
    if seg > 0:  # each segment turns left of the previous one by the world's spiral turn
        dx, dy = fs[r, SDX], fs[r, SDY]
        fs[r, SDX] = world.spiral_cos * dx - world.spiral_sin * dy
        fs[r, SDY] = world.spiral_sin * dx + world.spiral_cos * dy
    length = _SPIRAL_FIRST_M + (seg % _SPIRAL_SEGMENTS) * fs[r, DIS_INC]
    _set_goal(fs, ist, r, fs[r, SDX], fs[r, SDY], length, world, dt)
    ist[r, SEG] = seg + 1
    ist[r, MOTION] = MOTION_SPIRAL_RUN
    return True


@njit(cache=True, inline="always")
def _decide(ctl: CompiledController, fs: np.ndarray, ist: np.ndarray, snap: np.ndarray,
            r: int, step: int, seed: np.uint64, tape: PlumeTape, world: World,
            info: InfotaxisBuffers) -> None:
    """Run the interpreter until robot r has a motion for this step."""
    now = step * tape.dt_s
    for _ in range(4 * ctl.op.shape[0] + 8):  # every pass either starts a motion or moves on
        if ist[r, MOTION] == MOTION_SPIRAL_NEXT and _next_segment(fs, ist, r, now, world,
                                                                   tape.dt_s):
            return
        node = ist[r, NODE]
        while ctl.second[node] >= 0:  # a function: evaluate and descend
            if ctl.op[node] == 2 or _perception(ctl.op[node], ctl.par[node], fs, snap, r, now):
                node = node + 1
            else:
                node = ctl.second[node]
        nxt = ctl.cont[node]
        ist[r, NODE] = nxt if nxt >= 0 else 0
        _start_terminal(node, ctl, fs, ist, snap, r, step, seed, tape, world, info)
        if ist[r, MOTION] == MOTION_MOVE:
            return
    ist[r, MOTION] = MOTION_MOVE  # unreachable in a valid tree; stand still
    _set_goal(fs, ist, r, 1.0, 0.0, 0.0, world, tape.dt_s)


@njit(cache=True, inline="always")
def _account(fs: np.ndarray, r: int, x0: float, y0: float, ux: float, uy: float,
             sensing: bool) -> None:
    """Split the step's displacement into upwind / crosswind / downwind (for F3)."""
    dx = fs[r, X] - x0
    dy = fs[r, Y] - y0
    along = dx * ux + dy * uy  # = d·cos θ_u
    cross = abs(dx * uy - dy * ux)  # = d·max(cos θ_x, 0) for the nearer crosswind side
    if sensing:
        fs[r, UP_S] += max(along, 0.0)
        fs[r, CROSS_S] += cross
        fs[r, DOWN_S] += max(-along, 0.0)
    else:
        fs[r, UP_N] += max(along, 0.0)
        fs[r, CROSS_N] += cross
        fs[r, DOWN_N] += max(-along, 0.0)


@hot_kernel
def run_episode_kernel(ctl: CompiledController, tape: PlumeTape, world: World, fs: np.ndarray,
                       ist: np.ndarray, snap: np.ndarray, traj: np.ndarray, n_steps: int,
                       seed: np.uint64, stop_on_first: bool, record: bool,
                       info: InfotaxisBuffers) -> int:
    """Run the episode in place on the state arrays; returns the number of steps run.

    `fs` [n, F_COLUMNS] and `ist` [n, I_COLUMNS] hold the robots' state (x, y,
    heading set by the caller, the rest zero; LAST_ODOUR = −1e30, SUCCESS = −1);
    `snap` [n, 3] is scratch; `traj` [n_steps + 1, n, 3] is written when record;
    `info` holds the robots' Infotaxis state (empty for trees without it).
    """
    n = fs.shape[0]
    info_on = info.post.shape[0] > 0
    dt = tape.dt_s
    remaining = n
    for step in range(n_steps + 1):
        now = step * dt
        for r in range(n):  # sense, in the frame of this step
            if ist[r, SUCCESS] >= 0:
                continue
            fs[r, GAS], on = sense(tape, world, step, fs[r, X], fs[r, Y], fs[r, GAS])
            fs[r, SENSING] = 1.0 if on else 0.0
            if on:
                fs[r, LAST_ODOUR] = now
            if record:
                traj[step, r, 0] = fs[r, X]
                traj[step, r, 1] = fs[r, Y]
                traj[step, r, 2] = fs[r, SENSING]
            if info_on:
                wu, wv = anemometer(tape, step, fs[r, X], fs[r, Y])
                infotaxis_observe(info, r, step, fs[r, X], fs[r, Y], wu, wv, on)
            if near_source(tape, world, fs[r, X], fs[r, Y]):
                ist[r, SUCCESS] = step
                remaining -= 1
        if remaining == 0 or (stop_on_first and remaining < n) or step == n_steps:
            return step
        for r in range(n):  # teammates as they are at the start of the step
            snap[r, 0] = fs[r, X]
            snap[r, 1] = fs[r, Y]
            snap[r, 2] = fs[r, SENSING]
        for r in range(n):  # decide and move
            if ist[r, SUCCESS] >= 0:
                continue
            sensing = fs[r, SENSING] != 0.0
            if sensing:
                fs[r, N_SO] += 1.0
            else:
                fs[r, N_NSO] += 1.0
            if ist[r, MOTION] == MOTION_NONE or ist[r, MOTION] == MOTION_SPIRAL_NEXT:
                _decide(ctl, fs, ist, snap, r, step, seed, tape, world, info)
            x0 = fs[r, X]
            y0 = fs[r, Y]
            nx, ny, hx, hy, arrived = drive_step(world, x0, y0, fs[r, HX], fs[r, HY],
                                                 fs[r, GX], fs[r, GY], dt)
            fs[r, HX] = hx
            fs[r, HY] = hy
            fs[r, X] = nx
            fs[r, Y] = ny
            ist[r, LEFT] -= 1
            if arrived or ist[r, LEFT] <= 0:
                ist[r, MOTION] = (MOTION_SPIRAL_NEXT if ist[r, MOTION] == MOTION_SPIRAL_RUN
                                  else MOTION_NONE)
                if ist[r, MOTION_OP] == 11 and not arrived:  # blocked: cast the other way
                    fs[r, CROSS_SIDE] = -fs[r, CROSS_SIDE]
            wu, wv = anemometer(tape, step, x0, y0)
            speed = math.sqrt(wu * wu + wv * wv)
            if speed > 1e-9:
                _account(fs, r, x0, y0, -wu / speed, -wv / speed, sensing)
    return n_steps
