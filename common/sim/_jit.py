"""The decorator of the simulator's hot loops."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

from numba import njit

__all__ = ["hot_kernel"]

F = TypeVar("F", bound=Callable[..., Any])


def hot_kernel(fn: F) -> F:
    """``njit(cache=True)`` without numba's reference counting (NRT).

    Measured here (bench/kernel_overhead.py): every inlined helper taking a
    tuple of arrays (PlumeTape, World) cost ~40 ns per call in incref/decref
    calls, ~8x the work itself. A kernel built with this decorator must not
    allocate arrays; its caller passes every buffer in. It also releases the GIL,
    so a worker's transport threads run while it computes.
    """
    return njit(cache=True, nogil=True, _nrt=False)(fn)  # type: ignore[call-overload]
