"""Evaluation workers: pull jobs over Zenoh, run the numba kernels, return results."""

from workers._pool import run_workers, start_worker_processes
from workers._worker import Worker, warm_up, worker_main

__all__ = ["Worker", "run_workers", "start_worker_processes", "warm_up", "worker_main"]
