"""Evaluation workers: pull jobs over a link (Zenoh, or in-process), run the numba kernels,
return results."""

from workers._pool import run_workers, start_worker_processes
from workers._worker import (
    Worker,
    ZenohLink,
    batch_scheduling,
    lower_priority,
    warm_up,
    worker_main,
)

__all__ = ["Worker", "ZenohLink", "batch_scheduling", "lower_priority", "run_workers",
           "start_worker_processes", "warm_up", "worker_main"]
