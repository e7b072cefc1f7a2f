"""A slow, plain-Python interpreter of the controller semantics (tests only).

Written from docs/controllers.md, not from the kernel: each robot is an
object, the tree is walked recursively by a generator that yields motions.
It shares with the kernel only the physics functions (sensing, drive_step,
which have references of their own) and the counter-based random numbers.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from common.controllers._random import episode_uniform_py
from common.gp import Genome, PrimitiveSet
from common.sim import (
    EnvironmentInstance,
    anemometer,
    concentration_at,
    drive_step,
    motion_budget,
    near_source,
    sensor_output,
    sensor_update,
)

NT = {"all": None, "so": True, "nso": False}


@dataclass
class Robot:
    x: float
    y: float
    hx: float
    hy: float
    gas: float = 0.0
    sensing: bool = False
    last_odour: float = -1e30
    success: int = -1
    cross_side: float = 0.0  # casting side of wanderCrosswind: +1 left of upwind, −1 right
    walker: Iterator[object] | None = None
    motion: list[tuple[float, float, int]] = field(default_factory=list)


class ReferenceEpisode:
    def __init__(self, pset: PrimitiveSet, genome: Genome, instance: EnvironmentInstance,
                 poses: np.ndarray, seed: int, stop_on_first: bool) -> None:
        self.pset, self.g = pset, genome
        self.inst, self.tape, self.world = instance, instance.tape, instance.world
        self.dt = instance.config.dt_s
        self.seed, self.stop_on_first = seed, stop_on_first
        start = instance.config.sensor.last_detection_s
        self.robots = [Robot(p[0], p[1], math.cos(p[2]), math.sin(p[2]),
                             last_odour=-1e30 if start is None else start) for p in poses]
        self.ends = self._ends()

    # -- tree helpers -----------------------------------------------------------------
    def _ends(self) -> list[int]:
        arity = [self.pset.symbols[int(s)].arity for s in self.g.sym]
        ends = [0] * len(arity)

        def walk(i: int) -> int:
            j = i + 1
            for _ in range(arity[i]):
                j = walk(j)
            ends[i] = j
            return j

        walk(0)
        return ends

    def _name(self, i: int) -> str:
        return self.pset.symbols[int(self.g.sym[i])].name

    def _p(self, i: int, name: str) -> float:
        return float(self.g.par[i, self.pset.column(name)])

    def _cat(self, i: int, name: str) -> str:
        sym = self.pset.symbols[int(self.g.sym[i])]
        return str(sym.param(name).choices[int(self._p(i, name))])

    # -- perceptions ------------------------------------------------------------------
    def _mates(self, r: int, nt: str, radius: float) -> list[tuple[float, float]]:
        want = NT[nt]
        out = []
        for k, (x, y, s) in enumerate(self.snapshot):
            if k == r or (want is not None and s != want):
                continue
            me = self.robots[r]
            if (x - me.x) ** 2 + (y - me.y) ** 2 <= radius * radius:
                out.append((x, y))
        return out

    def _holds(self, i: int, r: int, now: float) -> bool:
        rb, name = self.robots[r], self._name(i)
        if name == "SO":
            return rb.sensing
        if name == "HSO":
            return now - rb.last_odour <= self._p(i, "t")
        return bool(self._mates(r, self._cat(i, "nt"), self._p(i, "r")))

    # -- the interpreter: yields one motion (list of segment goals or a callable) -----
    def _run(self, i: int, r: int) -> Iterator[object]:
        name = self._name(i)
        if name == "Progn":
            yield from self._run(i + 1, r)
            yield from self._run(self.ends[i + 1], r)
        elif name in ("SO", "HSO", "Neighbours"):
            child = i + 1 if self._holds(i, r, self.now) else self.ends[i + 1]
            yield from self._run(child, r)
        elif name == "spiral":
            yield ("spiral", i)
        else:
            yield ("move", i)

    def _forever(self, r: int) -> Iterator[object]:
        while True:
            yield from self._run(0, r)

    # -- motions ----------------------------------------------------------------------
    def _goal(self, r: int, dx: float, dy: float, length: float) -> tuple[float, float, int]:
        rb = self.robots[r]
        left = max(1, motion_budget(length, self.world, self.dt))
        rate = self.inst.config.robot.turn_rate_radps
        if rate is not None and length != 0.0:  # and the steps of turning towards the goal
            sign = 1.0 if length > 0.0 else -1.0
            angle = abs(math.atan2(rb.hx * sign * dy - rb.hy * sign * dx,
                                   rb.hx * sign * dx + rb.hy * sign * dy))
            left += math.ceil(angle / (rate * self.dt) - 1e-9)
        return rb.x + length * dx, rb.y + length * dy, left

    def _upwind(self, r: int, step: int) -> tuple[float, float]:
        rb = self.robots[r]
        wu, wv = anemometer(self.tape, step, rb.x, rb.y)
        speed = math.sqrt(wu * wu + wv * wv)
        return (-wu / speed, -wv / speed) if speed > 1e-9 else (rb.hx, rb.hy)

    def _move(self, i: int, r: int, step: int) -> tuple[float, float, int]:
        rb, name = self.robots[r], self._name(i)
        self.last_kind = name
        ux, uy = self._upwind(r, step)
        if name == "moveUpwind":
            return self._goal(r, ux, uy, self._p(i, "d"))
        if name in ("moveTowards", "moveAway"):
            mates = self._mates(r, self._cat(i, "nt"), self._p(i, "r"))
            if mates:
                cx = sum(m[0] for m in mates) / len(mates)
                cy = sum(m[1] for m in mates) / len(mates)
                dx, dy = cx - rb.x, cy - rb.y
                dist = math.sqrt(dx * dx + dy * dy)
                if dist >= 1e-9:
                    sign = 1.0 if name == "moveTowards" else -1.0
                    return self._goal(r, sign * dx / dist, sign * dy / dist, self._p(i, "d"))
            return self._goal(r, 1.0, 0.0, 0.0)
        if name == "wanderUpwind":
            bx, by, length = ux, uy, 0.5
        elif name == "wanderDownwind":
            bx, by, length = -ux, -uy, 0.5
        elif name == "wanderCrosswind":
            if rb.cross_side == 0.0:
                side = -uy * rb.hx + ux * rb.hy
                tie = abs(side) <= 1e-9 and episode_uniform_py(self.seed, step, r, 1) < 0.5
                rb.cross_side = -1.0 if side < -1e-9 or tie else 1.0
            bx, by, length = -uy * rb.cross_side, ux * rb.cross_side, 0.5
        else:  # moveRandom
            bx, by, length = rb.hx, rb.hy, self._p(i, "d")
        a = (2.0 * episode_uniform_py(self.seed, step, r, 0) - 1.0) * (math.pi / 4)
        ca, sa = math.cos(a), math.sin(a)
        return self._goal(r, ca * bx - sa * by, sa * bx + ca * by, length)

    def _spiral_segments(self, i: int, r: int) -> Iterator[tuple[float, float, int] | None]:
        """Yields each segment's goal when due; None = the spiral ended here."""
        rb = self.robots[r]
        total = 6 * max(0, round(self._p(i, "iters")))
        term, t = self._cat(i, "term"), self._p(i, "t")
        dx, dy = rb.hx, rb.hy
        for seg in range(total + 1):
            now = self.now
            lost = now - rb.last_odour
            halt = (term == "SO" and rb.sensing) or (term == "PL" and lost > t) or (
                term == "HSO" and lost <= t)
            if seg == total or halt:
                if seg == 0:  # halted before moving: stand still for one step
                    yield self._goal(r, 1.0, 0.0, 0.0)
                yield None
                return
            if seg > 0:
                c = math.cos(math.radians(self.inst.config.robot.spiral_turn_deg))
                s = math.sin(math.radians(self.inst.config.robot.spiral_turn_deg))
                dx, dy = c * dx - s * dy, s * dx + c * dy
            yield self._goal(r, dx, dy, 0.5 + (seg % 6) * self._p(i, "dis_inc"))

    def _next_goal(self, r: int, step: int) -> tuple[float, float, int]:
        rb = self.robots[r]
        while True:
            if rb.motion:  # a running spiral between segments
                goal = next(rb.motion[0])  # type: ignore[call-overload]
                if goal is not None:
                    self.last_kind = "spiral"
                    return goal
                rb.motion = []
            kind, i = next(rb.walker)  # type: ignore[arg-type, misc]
            if kind == "move":
                return self._move(i, r, step)
            self.last_kind = "spiral"
            rb.motion = [self._spiral_segments(i, r)]  # type: ignore[list-item]

    # -- the episode ------------------------------------------------------------------
    def run(self) -> tuple[np.ndarray, np.ndarray]:
        n_steps, n = self.inst.config.n_steps, len(self.robots)
        traj = np.zeros((n_steps + 1, n, 3), dtype=np.float32)
        active: dict[int, tuple[float, float, int]] = {}
        self.kind: dict[int, str] = {}
        self.last_kind = ""
        for rb_i, rb in enumerate(self.robots):
            rb.walker = self._forever(rb_i)
        last_step = n_steps
        for step in range(n_steps + 1):
            self.now = step * self.dt
            for r, rb in enumerate(self.robots):
                if rb.success >= 0:
                    continue
                c = concentration_at(self.tape, step, rb.x, rb.y)
                if self.world.filter_saturated:
                    c = min(c, self.world.saturation_ngm3)
                rb.gas = sensor_update(rb.gas, c, self.world.filter_alpha)
                rb.sensing = sensor_output(rb.gas, self.world.detection_ngm3,
                                           self.world.saturation_ngm3) > 0.0
                if rb.sensing:
                    rb.last_odour = self.now
                traj[step, r] = (rb.x, rb.y, 1.0 if rb.sensing else 0.0)
                if near_source(self.tape, self.world, rb.x, rb.y):
                    rb.success = step
            found = [rb.success >= 0 for rb in self.robots]
            if all(found) or (self.stop_on_first and any(found)) or step == n_steps:
                last_step = step
                break
            self.snapshot = [(rb.x, rb.y, rb.sensing) for rb in self.robots]
            for r, rb in enumerate(self.robots):
                if rb.success >= 0:
                    continue
                if r not in active:
                    active[r] = self._next_goal(r, step)
                    self.kind[r] = self.last_kind
                gx, gy, left = active[r]
                nx, ny, rb.hx, rb.hy, arrived = drive_step(self.world, rb.x, rb.y, rb.hx, rb.hy,
                                                           gx, gy, self.dt)
                rb.x, rb.y = nx, ny
                left -= 1
                if arrived or left <= 0:
                    del active[r]
                    if self.kind[r] == "wanderCrosswind" and not arrived:
                        rb.cross_side = -rb.cross_side  # blocked: cast the other way
                else:
                    active[r] = (gx, gy, left)
        for r, rb in enumerate(self.robots):
            last = rb.success if rb.success >= 0 else last_step
            traj[last + 1:, r] = traj[last, r]
        return traj, np.array([rb.success for rb in self.robots])
