"""`plumeforge worker`: N worker processes started with spawn, each its own session."""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import time
from typing import Any

from workers._worker import Worker, lower_priority, worker_main

__all__ = ["run_workers", "start_worker_processes"]

log = logging.getLogger("plumeforge.worker")


def start_worker_processes(connect: str, processes: int, prefix: str = "plumeforge",
                           log_level: str = "INFO", zenoh_config: str | None = None,
                           worker: type[Worker] = Worker, warm: bool = True,
                           batch: bool = True) -> list[multiprocessing.process.BaseProcess]:
    """Start `processes` spawned worker processes (spawn: never fork a Zenoh session);
    `worker` is the loop they run (a benchmark's may answer without evaluating); `batch`:
    they run as batch work (worker_main)."""
    ctx = multiprocessing.get_context("spawn")
    procs: list[multiprocessing.process.BaseProcess] = [
        ctx.Process(target=worker_main, args=(connect, prefix, processes),
                    kwargs={"log_level": log_level, "zenoh_config": zenoh_config,
                            "worker": worker, "warm": warm, "batch": batch},
                    name=f"worker-{k}", daemon=False)
        for k in range(processes)]
    for p in procs:
        p.start()
    return procs


def run_workers(connect: str, processes: int, prefix: str = "plumeforge",
                log_level: str = "INFO", zenoh_config: str | None = None,
                nice: int = 5) -> int:
    """Run the processes until they exit; SIGTERM/SIGINT are passed on to them. With `nice`
    > 0 they run that much nicer, as batch work: the machine's own programs go first."""
    lower_priority(nice)  # this process too: what it starts inherits both from the start
    procs = start_worker_processes(connect, processes, prefix, log_level, zenoh_config,
                                   batch=nice > 0)

    def stop(signum: int, frame: Any) -> None:
        for p in procs:
            if p.is_alive() and p.pid is not None:
                os.kill(p.pid, signal.SIGTERM)

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    while any(p.is_alive() for p in procs):
        time.sleep(0.2)
    return max((p.exitcode or 0) for p in procs)
