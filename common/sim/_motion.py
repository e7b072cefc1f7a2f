"""Low-level motion: drive a robot one step towards its goal (thesis 4.1).

The robot is a disc (radius 0.08 m) driven differentially at up to 0.5 m/s,
without friction, acceleration or actuator noise. A differential drive with
0.5 m/s wheels 0.16 m apart turns at 6.25 rad/s, i.e. π rad within one 0.5 s
step, so by default (`robot.turn_rate_radps: null`) the robot faces its
direction of motion at once, and 0.5 m at 0.5 m/s lasts exactly 2 steps.
With a turn rate ω, a robot whose heading is off its direction of motion by
more than ω·Δt spends the step rotating in place by ω·Δt (the author's public
simulator turns at 0.3 rad/s before it moves: docs/fidelity.md, "Kinematics").

The direction comes from a potential field: unit attraction to the goal plus
Khatib repulsion η(1/d − 1/d0)/d² from every laser beam (fan of
`laser_beams` over `laser_fov_rad` centred on the goal direction) that sees a
wall or obstacle closer than d0 (the robot's `influence_m`, from its
surface). A step never ends with the disc overlapping a wall or obstacle: a
blocked step is shortened by bisection, or not taken at all.
"""

from __future__ import annotations

import math

from numba import njit

from common.sim._geometry import clearance, raycast
from common.sim._tape import World

__all__ = ["REPULSION_M2", "drive_step", "goal_steps", "motion_budget", "turn_steps"]

REPULSION_M2 = 0.02  # η of the repulsive potential, m² per beam


@njit(cache=True, inline="always")
def motion_budget(distance_m: float, world: World, dt_s: float) -> int:
    """Steps a motion of `distance_m` may last: enough at full speed, plus 2 for detours."""
    return int(math.ceil(abs(distance_m) / (world.max_speed_mps * dt_s) - 1e-9)) + 2


@njit(cache=True, inline="always")
def turn_steps(world: World, hx: float, hy: float, dx: float, dy: float, dt_s: float) -> int:
    """Steps spent turning from heading (hx, hy) to the unit (dx, dy): 0 when turns are
    instant."""
    if world.turn_rate_radps <= 0.0:
        return 0
    angle = abs(math.atan2(hx * dy - hy * dx, hx * dx + hy * dy))
    return int(math.ceil(angle / (world.turn_rate_radps * dt_s) - 1e-9))


@njit(cache=True, inline="always")
def goal_steps(world: World, x: float, y: float, hx: float, hy: float, gx: float, gy: float,
               dt_s: float) -> int:
    """Steps a motion from (x, y), heading along (hx, hy), to the goal (gx, gy) may last:
    its :func:`motion_budget` (at least one), plus the steps of turning towards the goal."""
    dx = gx - x
    dy = gy - y
    dist = math.sqrt(dx * dx + dy * dy)
    steps = max(1, motion_budget(dist, world, dt_s))
    if dist > 1e-9:
        steps += turn_steps(world, hx, hy, dx / dist, dy / dist, dt_s)
    return steps


@njit(cache=True, inline="always")
def _direction(world: World, x: float, y: float, ux: float, uy: float) -> tuple[float, float]:
    """Potential-field direction from the goal's unit vector (ux, uy)."""
    if clearance(world, x, y) - world.robot_radius_m >= world.influence_m:
        return ux, uy  # no beam can see anything closer than d0: straight to the goal
    fx = ux
    fy = uy
    d0 = world.influence_m
    for b in range(world.laser_beams):  # beam b: the goal direction rotated by its offset
        bx = ux * world.beam_cos[b] - uy * world.beam_sin[b]
        by = ux * world.beam_sin[b] + uy * world.beam_cos[b]
        d = raycast(world, x, y, bx, by, world.laser_range_m) - world.robot_radius_m
        if d < d0:
            d = max(d, 1e-3)
            rep = REPULSION_M2 * (1.0 / d - 1.0 / d0) / (d * d)
            fx -= rep * bx
            fy -= rep * by
    norm = math.sqrt(fx * fx + fy * fy)
    if norm < 1e-9:
        return ux, uy
    return fx / norm, fy / norm


@njit(cache=True, inline="always")
def drive_step(world: World, x: float, y: float, hx: float, hy: float, gx: float, gy: float,
               dt_s: float) -> tuple[float, float, float, float, bool]:
    """One step towards (gx, gy) of a robot heading along the unit (hx, hy).

    Returns the new x, y, the unit heading the robot ends the step with (the
    direction it moved in; its old heading when it did not move, or turned in
    place) and whether it arrived at the goal.
    """
    dx = gx - x
    dy = gy - y
    dist = math.sqrt(dx * dx + dy * dy)
    if dist < 1e-9:
        return x, y, hx, hy, True
    reach = world.max_speed_mps * dt_s
    final = dist <= reach + 1e-9  # the goal is within this step (rounding included)
    step = dist if final else reach
    ux = dx / dist
    uy = dy / dist
    ex, ey = _direction(world, x, y, ux, uy)
    if world.turn_rate_radps > 0.0:  # turn in place first when the heading is far off
        off = math.atan2(hx * ey - hy * ex, hx * ex + hy * ey)
        most = world.turn_rate_radps * dt_s
        if abs(off) > most + 1e-9:
            a = most if off > 0.0 else -most
            ca = math.cos(a)
            sa = math.sin(a)
            return x, y, ca * hx - sa * hy, sa * hx + ca * hy, False
    r = world.robot_radius_m
    straight = ex == ux and ey == uy
    if final and straight:
        nx, ny = gx, gy  # land exactly on the goal: no residual step later
    else:
        nx = x + step * ex
        ny = y + step * ey
    if clearance(world, nx, ny) >= r:
        return nx, ny, ex, ey, final and straight
    lo = 0.0  # bisection on the step length: lo is known safe
    hi = step
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        if clearance(world, x + mid * ex, y + mid * ey) >= r:
            lo = mid
        else:
            hi = mid
    if lo == 0.0:  # blocked: the robot keeps its heading
        return x, y, hx, hy, False
    return x + lo * ex, y + lo * ey, ex, ey, False
