"""Counter-based random numbers for episodes: u(seed, step, robot, slot) ∈ [0, 1).

Each motion start draws from a hash of its coordinates (splitmix64 over the
episode seed and a counter), not from a sequential generator. So the numbers
do not depend on the order of draws or on the number of robots stepping
before, and a plain-Python interpreter reproduces them exactly.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["MAX_ROBOTS", "episode_uniform", "episode_uniform_py"]

MAX_ROBOTS = 1024
_SLOTS = 4
_M64 = 0xFFFFFFFFFFFFFFFF


@njit(cache=True, inline="always")
def _splitmix(z: np.uint64) -> np.uint64:
    z = z + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def episode_uniform(seed: np.uint64 | int, step: int, robot: int, slot: int) -> float:
    """Uniform [0, 1) for (episode seed, step, robot, slot)."""
    counter = np.uint64((step * MAX_ROBOTS + robot) * _SLOTS + slot)
    z = _splitmix(np.uint64(seed) ^ _splitmix(counter))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


def _splitmix_py(z: int) -> int:
    z = (z + 0x9E3779B97F4A7C15) & _M64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _M64
    return z ^ (z >> 31)


def episode_uniform_py(seed: int, step: int, robot: int, slot: int) -> float:
    """The same number in plain Python (for the reference interpreter)."""
    counter = ((step * MAX_ROBOTS + robot) * _SLOTS + slot) & _M64
    z = _splitmix_py((seed & _M64) ^ _splitmix_py(counter))
    return (z >> 11) * (1.0 / 9007199254740992.0)
