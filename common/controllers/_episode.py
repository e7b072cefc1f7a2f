"""Running one episode of a compiled controller on an instance (Python side)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from common.controllers._compile import CompiledController
from common.controllers._kernel import (
    CROSS_N,
    CROSS_S,
    DOWN_N,
    DOWN_S,
    F_COLUMNS,
    HX,
    HY,
    I_COLUMNS,
    LAST_ODOUR,
    N_NSO,
    N_SO,
    SUCCESS,
    UP_N,
    UP_S,
    X,
    Y,
    run_episode_kernel,
)
from common.controllers._random import MAX_ROBOTS
from common.infotaxis import P_DT_OBS, P_EVERY, InfotaxisBuffers, empty_buffers, make_buffers
from common.sim import EnvironmentInstance, PlumeTape, World

__all__ = ["EpisodeResult", "run_episode"]


@dataclass(frozen=True)
class EpisodeResult:
    """What one episode returns, per robot where it is an array.

    `up_*`, `cross_*`, `down_*` are the summed displacement components (m)
    upwind, crosswind and downwind on steps sensing (`_s`) and not sensing
    odour (`_n`); `n_so`/`n_nso` count those steps.
    """

    dt_s: float
    steps_run: int
    success_step: np.ndarray  # int64 [n], −1 = did not reach the source
    final_distance_m: np.ndarray  # float64 [n], to the nearest source
    n_so: np.ndarray
    n_nso: np.ndarray
    up_s: np.ndarray
    cross_s: np.ndarray
    down_s: np.ndarray
    up_n: np.ndarray
    cross_n: np.ndarray
    down_n: np.ndarray
    trajectory: np.ndarray | None  # float32 [steps + 1, n, 3]: x, y, sensing
    max_distance_m: float  # D of the fitness functions on this instance
    infotaxis: InfotaxisBuffers | None = None  # final maps / wind estimates, Infotaxis trees

    @property
    def mean_final_distance_m(self) -> float:
        """The robots' mean distance to the source at the end (np.mean's value)."""
        return float(self.final_distance_m.sum()) / self.final_distance_m.size

    @property
    def success_any(self) -> bool:
        return bool((self.success_step >= 0).any())

    @property
    def success_all(self) -> bool:
        return bool((self.success_step >= 0).all())

    def search_time_s(self, team_rule: str) -> float:
        """Search duration: until the first ('any') or last ('all') arrival, else the limit."""
        found = self.success_step[self.success_step >= 0]
        if team_rule == "any" and found.size:
            return float(found.min() * self.dt_s)
        if team_rule == "all" and found.size == self.success_step.size:
            return float(found.max() * self.dt_s)
        return float(self.steps_run * self.dt_s)


@njit(cache=True, nogil=True)
def _episode_arrays(ctl: CompiledController, tape: PlumeTape, world: World, poses: np.ndarray,
                    n_steps: int, seed: np.uint64, stop_on_first: bool, record: bool,
                    info: InfotaxisBuffers
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, np.ndarray]:
    """Allocate the state, run the kernel, pad the trajectory, measure final distances."""
    n = poses.shape[0]
    fs = np.zeros((n, F_COLUMNS))
    ist = np.zeros((n, I_COLUMNS), dtype=np.int64)
    for r in range(n):
        fs[r, X] = poses[r, 0]
        fs[r, Y] = poses[r, 1]
        fs[r, HX] = np.cos(poses[r, 2])
        fs[r, HY] = np.sin(poses[r, 2])
        fs[r, LAST_ODOUR] = world.last_detection_s
        ist[r, SUCCESS] = -1
    snap = np.zeros((n, 3))
    traj = np.zeros((n_steps + 1 if record else 0, n, 3), dtype=np.float32)
    steps = run_episode_kernel(ctl, tape, world, fs, ist, snap, traj, n_steps, seed,
                               stop_on_first, record, info)
    final = np.empty(n)
    for r in range(n):
        if record:  # a robot that stopped keeps its last pose in the remaining rows
            last = ist[r, SUCCESS] if ist[r, SUCCESS] >= 0 else steps
            for k in range(last + 1, n_steps + 1):
                traj[k, r] = traj[last, r]
        best = np.inf
        for s in range(tape.sources.shape[0]):
            best = min(best, np.hypot(fs[r, X] - tape.sources[s, 0],
                                      fs[r, Y] - tape.sources[s, 1]))
        final[r] = best
    return fs, ist, traj, steps, final


def run_episode(ctl: CompiledController, instance: EnvironmentInstance, poses: np.ndarray,
                seed: int, stop_on_first: bool = False, record: bool = False) -> EpisodeResult:
    """Run `ctl` on every robot of `poses` [n, 3] (x, y, heading) over the instance.

    `stop_on_first` ends the episode when any robot reaches the source
    (validation); otherwise it runs until all have, or the time limit.
    """
    n = poses.shape[0]
    if not 1 <= n <= MAX_ROBOTS:
        raise ValueError(f"robots must be in [1, {MAX_ROBOTS}], got {n}")
    info = empty_buffers()
    if ctl.infotaxis.size:
        params = ctl.infotaxis.copy()
        params[P_DT_OBS] = params[P_EVERY] * instance.config.dt_s
        info = make_buffers(params, n, instance.world.width_m, instance.world.height_m)
    fs, ist, traj, steps, final = _episode_arrays(
        ctl, instance.tape, instance.world, np.ascontiguousarray(poses, dtype=np.float64),
        instance.config.n_steps, np.uint64(seed & 0xFFFFFFFFFFFFFFFF), stop_on_first, record,
        info)
    return EpisodeResult(
        dt_s=instance.config.dt_s, steps_run=int(steps), success_step=ist[:, SUCCESS],
        final_distance_m=final, n_so=fs[:, N_SO], n_nso=fs[:, N_NSO], up_s=fs[:, UP_S],
        cross_s=fs[:, CROSS_S], down_s=fs[:, DOWN_S], up_n=fs[:, UP_N],
        cross_n=fs[:, CROSS_N], down_n=fs[:, DOWN_N], trajectory=traj if record else None,
        max_distance_m=instance.max_distance_m,
        infotaxis=info if ctl.infotaxis.size else None,
    )
