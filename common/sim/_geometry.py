"""Arena geometry: clearance to walls and obstacles, laser range finder rays."""

from __future__ import annotations

import math

from numba import njit

from common.sim._tape import World

__all__ = ["clearance", "has_obstacles", "raycast"]

_FAR = 1e9


@njit(cache=True, inline="always")
def has_obstacles(world: World) -> bool:
    return world.rects.shape[0] + world.circles.shape[0] > 0


@njit(cache=True, inline="always")
def clearance(world: World, x: float, y: float) -> float:
    """Distance (m) from (x, y) to the nearest wall or obstacle surface; < 0 inside one."""
    c = min(x, world.width_m - x, y, world.height_m - y)
    for k in range(world.rects.shape[0]):
        x0, y0, x1, y1 = world.rects[k, 0], world.rects[k, 1], world.rects[k, 2], world.rects[k, 3]
        dx = max(x0 - x, 0.0, x - x1)
        dy = max(y0 - y, 0.0, y - y1)
        if dx == 0.0 and dy == 0.0:  # inside: minus the distance to the nearest side
            d = -min(x - x0, x1 - x, y - y0, y1 - y)
        else:
            d = math.sqrt(dx * dx + dy * dy)
        c = min(c, d)
    for k in range(world.circles.shape[0]):
        dx = x - world.circles[k, 0]
        dy = y - world.circles[k, 1]
        c = min(c, math.sqrt(dx * dx + dy * dy) - world.circles[k, 2])
    return c


@njit(cache=True, inline="always")
def raycast(world: World, x: float, y: float, ca: float, sa: float, max_range: float) -> float:
    """Range (m) along the unit direction (ca, sa) from (x, y) to the first wall or
    obstacle, capped at max_range."""
    best = max_range
    # arena walls (the ray starts inside the arena)
    if ca > 1e-12:
        best = min(best, (world.width_m - x) / ca)
    elif ca < -1e-12:
        best = min(best, -x / ca)
    if sa > 1e-12:
        best = min(best, (world.height_m - y) / sa)
    elif sa < -1e-12:
        best = min(best, -y / sa)
    for k in range(world.rects.shape[0]):  # slab method
        t_near = -_FAR
        t_far = _FAR
        for axis in range(2):
            o = x if axis == 0 else y
            d = ca if axis == 0 else sa
            lo = world.rects[k, axis]
            hi = world.rects[k, axis + 2]
            if abs(d) < 1e-12:
                if o < lo or o > hi:
                    t_near = _FAR
                continue
            t0 = (lo - o) / d
            t1 = (hi - o) / d
            if t0 > t1:
                t0, t1 = t1, t0
            t_near = max(t_near, t0)
            t_far = min(t_far, t1)
        if t_near <= t_far and t_far >= 0.0:
            best = min(best, max(t_near, 0.0))
    for k in range(world.circles.shape[0]):
        ox = x - world.circles[k, 0]
        oy = y - world.circles[k, 1]
        b = ox * ca + oy * sa
        c = ox * ox + oy * oy - world.circles[k, 2] ** 2
        disc = b * b - c
        if disc >= 0.0:
            t = -b - math.sqrt(disc)
            if t < 0.0:
                t = -b + math.sqrt(disc) if c < 0.0 else -1.0
            if t >= 0.0:
                best = min(best, t)
    return max(best, 0.0)
