"""A fixed scripted controller for benchmarks and demos: surge and cast.

While sensing odour the robot moves 0.5 m straight upwind (surge); otherwise
it casts crosswind in a zig-zag whose legs grow by one 0.5 m motion per turn.
It reads its sensors when a motion ends, like the GP controllers. The
general episode kernel, which interprets evolved trees, builds on the same
sensing and motion functions.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from common.sim._jit import hot_kernel
from common.sim._motion import drive_step, goal_steps
from common.sim._sensing import anemometer, sense
from common.sim._tape import PlumeTape, World

__all__ = ["near_source", "surge_cast_episode"]

_LEG_M = 0.5
# float state columns: x, y, heading x, heading y, gas, goal x, goal y, cast side
_X, _Y, _HX, _HY, _GAS, _GX, _GY, _SIDE = range(8)
# int state columns: steps left in the motion, cast leg length, motions done in the leg
_LEFT, _LEG, _LEG_DONE = range(3)


@njit(cache=True, inline="always")
def near_source(tape: PlumeTape, world: World, x: float, y: float) -> bool:
    """Whether (x, y) is within the success radius of any source."""
    r2 = world.success_radius_m * world.success_radius_m
    for s in range(tape.sources.shape[0]):
        dx = x - tape.sources[s, 0]
        dy = y - tape.sources[s, 1]
        if dx * dx + dy * dy < r2:
            return True
    return False


def surge_cast_episode(tape: PlumeTape, world: World, poses: np.ndarray, n_steps: int,
                       record: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the surge/cast controller on every robot of `poses` [n, 3] (x, y, heading).

    Returns (success_step int64 [n] with −1 for none, final poses float64 [n, 3],
    trajectory float32 [n_steps + 1, n, 3] of x, y, sensing — empty unless record;
    after a robot's success its rows repeat its last pose).
    """
    n = poses.shape[0]
    fs = np.zeros((n, 8))
    fs[:, _X] = poses[:, 0]
    fs[:, _Y] = poses[:, 1]
    fs[:, _HX] = np.cos(poses[:, 2])
    fs[:, _HY] = np.sin(poses[:, 2])
    fs[:, _SIDE] = 1.0
    ist = np.zeros((n, 3), dtype=np.int64)
    ist[:, _LEG] = 2
    success = np.full(n, -1, dtype=np.int64)
    traj = np.zeros((n_steps + 1 if record else 0, n, 3), dtype=np.float32)
    _run(tape, world, fs, ist, success, traj, n_steps, record)
    for r in np.flatnonzero(success >= 0) if record else ():
        traj[success[r] + 1 :, r] = traj[success[r], r]  # a robot that arrived stays there
    final = np.stack([fs[:, _X], fs[:, _Y], np.arctan2(fs[:, _HY], fs[:, _HX])], axis=1)
    return success, final, traj


# _nrt=False: the hot loop allocates nothing, and without reference counting the
# inlined sensing/motion functions cost a few ns instead of ~40 ns per call.
@hot_kernel
def _run(tape: PlumeTape, world: World, fs: np.ndarray, ist: np.ndarray,
         success: np.ndarray, traj: np.ndarray, n_steps: int, record: bool) -> None:
    n = fs.shape[0]
    dt = tape.dt_s
    active = n
    for step in range(n_steps + 1):
        for r in range(n):
            if success[r] >= 0:
                continue
            x = fs[r, _X]
            y = fs[r, _Y]
            fs[r, _GAS], sensing = sense(tape, world, step, x, y, fs[r, _GAS])
            if record:
                traj[step, r, 0] = x
                traj[step, r, 1] = y
                traj[step, r, 2] = 1.0 if sensing else 0.0
            if near_source(tape, world, x, y):
                success[r] = step
                active -= 1
                continue
            if step == n_steps:
                continue
            if ist[r, _LEFT] == 0:  # the previous motion ended: read sensors, choose the next
                wu, wv = anemometer(tape, step, x, y)
                speed = math.sqrt(wu * wu + wv * wv) + 1e-12
                if sensing:  # surge: straight upwind
                    dx, dy = -wu / speed, -wv / speed
                    ist[r, _LEG] = 2
                    ist[r, _LEG_DONE] = 0
                else:  # cast: crosswind, turning after a leg that grows each turn
                    dx, dy = -fs[r, _SIDE] * wv / speed, fs[r, _SIDE] * wu / speed
                    ist[r, _LEG_DONE] += 1
                    if ist[r, _LEG_DONE] >= ist[r, _LEG]:
                        fs[r, _SIDE] = -fs[r, _SIDE]
                        ist[r, _LEG] += 1
                        ist[r, _LEG_DONE] = 0
                fs[r, _GX] = x + _LEG_M * dx
                fs[r, _GY] = y + _LEG_M * dy
                ist[r, _LEFT] = goal_steps(world, x, y, fs[r, _HX], fs[r, _HY], fs[r, _GX],
                                           fs[r, _GY], dt)
            nx, ny, hx, hy, arrived = drive_step(world, x, y, fs[r, _HX], fs[r, _HY],
                                                 fs[r, _GX], fs[r, _GY], dt)
            fs[r, _HX] = hx
            fs[r, _HY] = hy
            fs[r, _X] = nx
            fs[r, _Y] = ny
            ist[r, _LEFT] = 0 if arrived else ist[r, _LEFT] - 1
        if active == 0:
            break
