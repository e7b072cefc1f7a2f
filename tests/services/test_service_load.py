"""Liveness under load: with both cores kept busy by other processes, `plumeforge up`'s live
local workers are never taken for gone. A link lease that runs out on a starved machine
makes a worker unreachable for its grace (docs/service.md, "Failure handling"), not gone:
it keeps its jobs and its row stays live.

Spinning processes alone did not make a lease run out here (the same test with
`--worker-grace 0` passed too), so one worker is also starved outright: stopped 3 s of
every 6 s (SIGSTOP, SIGCONT), longer than its 2 s link lease, again and again. Without the
grace that worker leaves and rejoins every cycle (`--worker-grace 0` fails this test).

PLUMEFORGE_LOAD_SECONDS sets how long the load lasts: 24 s (four starvation cycles) by
default, so the suite keeps its time budget; ``PLUMEFORGE_LOAD_SECONDS=360 .venv/bin/pytest
tests/services/test_service_load.py`` is the long run (docs/service.md gives its result)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from tests.services.procs import Up, children, is_worker, wait_for

pytestmark = pytest.mark.slow

SECONDS = float(os.environ.get("PLUMEFORGE_LOAD_SECONDS", "24"))
LONG = {"name": "loaded", "algorithm": "g1", "environment": "stable", "start": "corner",
        "fitness": "F2", "evaluations": 3, "population": 100, "generations": 100_000,
        "seed": 13, "validation_instances": 3}


def hogs(n: int) -> list[subprocess.Popen[bytes]]:
    """`n` processes spinning on a core each (at nice 5: the cores stay busy, and the rest
    of the test suite, sharing them, still gets most of them)."""
    return [subprocess.Popen([sys.executable, "-c", "import os; os.nice(5)\nwhile True: pass"],
                             start_new_session=True) for _ in range(n)]


def starve(pid: int, stop: threading.Event, off_s: float = 3.0, on_s: float = 3.0) -> int:
    """Stop `pid` for `off_s` of every `off_s + on_s` seconds until `stop`; the cycles."""
    cycles = 0
    while not stop.is_set():
        os.kill(pid, signal.SIGSTOP)
        stop.wait(off_s)
        os.kill(pid, signal.SIGCONT)
        cycles += 1
        stop.wait(on_s)
    return cycles


def test_live_local_workers_are_never_taken_for_gone_under_load(tmp_path: Path) -> None:
    up = Up(tmp_path, "--workers", "2", "--log-level", "INFO")
    load: list[subprocess.Popen[bytes]] = []
    try:
        wait_for(lambda: up.workers()["live_processes"] == 2, 300, "the local workers")
        ids = {w["worker_id"] for w in up.workers()["workers"]}
        run_id = up.submit(LONG)
        wait_for(lambda: up.run(run_id)["generations_done"] >= 1, 300, "a first generation")
        load = hogs(os.cpu_count() or 1)
        starved = next(p for p in children(up.proc.pid) if is_worker(p))
        stop, cycles = threading.Event(), [0]
        starver = threading.Thread(target=lambda: cycles.__setitem__(0, starve(starved, stop)))
        starver.start()
        end, samples, generations_before = time.time() + SECONDS, 0, up.run(
            run_id)["generations_done"]
        while time.time() < end:
            seen = up.workers()
            rows = {w["worker_id"]: w for w in seen["workers"]}
            assert set(rows) == ids, seen  # nobody new: nobody left and came back
            gone = [w for w in rows.values() if not w["live"]]
            assert not gone, f"a live worker was taken for gone under load: {gone}"
            samples += 1
            time.sleep(1.0)
        stop.set()
        starver.join()
        assert cycles[0] >= SECONDS / 6 - 1
        assert up.workers()["back_within_grace"] >= cycles[0] // 2  # leases did run out
        progressed = up.run(run_id)["generations_done"] - generations_before
        assert progressed > 0  # the run went on under the load
        assert samples >= SECONDS / 5
        log = up.log.with_suffix(".err").read_text()
        assert " left; " not in log, [ln for ln in log.splitlines() if " left; " in ln]
        up.http.post(f"/api/runs/{run_id}/cancel")
    finally:
        if "stop" in locals():
            stop.set()
        for p in load:
            p.kill()
            p.wait()
        up.close()
