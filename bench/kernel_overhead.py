"""Why the hot loops are compiled without numba's reference counting.

`python bench/kernel_overhead.py` times 10^6 free-space `drive_step` calls
(inlined; World is a tuple holding arrays) in a loop compiled with and
without NRT, and prints ns per call for both.
"""

import time

from numba import njit

from common.config import load_environment
from common.sim import drive_step, make_world
from common.sim._jit import hot_kernel


def _loop(world, n):  # type: ignore[no-untyped-def]
    s = 0.0
    for i in range(n):
        x, y, _, _, _ = drive_step(world, 20.0 + i * 1e-9, 20.0, 19.5, 20.0, 0.5)
        s += x + y
    return s


if __name__ == "__main__":
    world = make_world(load_environment("stable"))
    n = 1_000_000
    for label, kernel in (("with NRT", njit(_loop)), ("without NRT", hot_kernel(_loop))):
        kernel(world, 10)
        t0 = time.perf_counter()
        kernel(world, n)
        print(f"drive_step {label:12s} {1e9 * (time.perf_counter() - t0) / n:6.1f} ns/call")
