"""Store faults under a real `plumeforge up` (its API, its event stream, a real SQLite
file), and what becomes of a run that fails.

- The store locked by another process's connection for three busy timeouts, or its disk
  full: the run pauses (``store_fault`` events on GET /api/events, nothing committed),
  then ends with exactly the numbers of an undisturbed run.
- A run failed for good (a job past --max-attempts): `up --exit-when-done` exits 1; a
  later `up` resumes it on request (200), from its last committed generation, and it
  ends as an undisturbed run.
"""

from __future__ import annotations

import errno
import os
import signal
import sqlite3
import subprocess
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from plumeforge.cli._client import sse_events
from tests.services.procs import (
    Up,
    api_serving,
    committed_generations,
    free_port,
    individuals_per_generation,
    jobs_held,
    last_json,
    local_reference,
    spawn,
    stop,
    stored_outcome,
    wait_for,
    write_experiment,
)

pytestmark = pytest.mark.slow

SLOW = {"name": "slowish", "population": 240, "generations": 6, "evaluations": 8}
BUSY_S = 1.0  # the store's SQLite busy timeout in these tests (30 s by default)


class Stream:
    """The events of GET /api/events, read on a thread."""

    def __init__(self, port: int) -> None:
        self.events: list[tuple[str, dict[str, Any]]] = []
        self.opened = threading.Event()
        threading.Thread(target=self._read, args=(f"http://127.0.0.1:{port}",),
                         daemon=True).start()
        assert self.opened.wait(60), "the event stream never opened"

    def _read(self, url: str) -> None:
        try:
            for kind, data in sse_events(url, timeout_s=120):
                if kind == "open":
                    self.opened.set()
                else:
                    self.events.append((kind, data))
        except Exception:  # `up` has stopped: the events so far are what it sent
            return

    def of(self, kind: str) -> list[dict[str, Any]]:
        return [d for k, d in list(self.events) if k == kind]


def _up(tmp_path: Path, db: Path, exp: Path, *args: str) -> tuple[subprocess.Popen[bytes], int]:
    """`up` on `db` running `exp` to its end, with one local worker, its API on a port."""
    port = free_port()
    proc = spawn("up", "--workers", "1", "--db", str(db), "--zenoh",
                 f"tcp/127.0.0.1:{free_port()}", "--port", str(port), "--submit", str(exp),
                 "--exit-when-done", "--json", *args, log=tmp_path / "up")
    return proc, port


def _ends_identical(tmp_path: Path, db: Path, reference: dict[str, Any]) -> str:
    (summary,) = last_json(tmp_path / "up.out")
    assert summary["status"] == "finished"
    assert summary["best_fitness"] == reference["best_fitness"]
    assert summary["population_sha256"] == reference["population_sha256"]
    assert summary["genome_sha256"] == reference["genome_sha256"]
    per_generation = individuals_per_generation(db)
    assert sorted(per_generation) == list(range(SLOW["generations"]))
    assert all(rows == distinct for rows, distinct in per_generation.values())  # each once
    return str(summary["run_id"])


def _paused(stream: Stream, db: Path, what: str) -> None:
    """Store faults come, and nothing is committed for three busy timeouts."""
    wait_for(lambda: stream.of("store_fault"), 120, f"a store fault ({what})")
    held = committed_generations(db)
    time.sleep(3 * BUSY_S)
    assert committed_generations(db) == held < SLOW["generations"]
    assert len(stream.of("store_fault")) >= 2


def test_a_store_locked_past_its_busy_timeout_pauses_the_run(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PLUMEFORGE_SQLITE_BUSY_TIMEOUT_S", str(BUSY_S))
    exp = write_experiment(tmp_path, **SLOW)
    reference = local_reference(exp)
    db = tmp_path / "run.db"
    up, port = _up(tmp_path, db, exp)
    try:
        wait_for(lambda: committed_generations(db) >= 1, 600, "generation 0")
        stream = Stream(port)
        holder = sqlite3.connect(db, timeout=60, isolation_level=None)
        holder.execute("BEGIN EXCLUSIVE")  # another writer, holding the lock
        locked_at = time.monotonic()
        try:
            _paused(stream, db, "the lock")
        finally:
            holder.execute("COMMIT")
            holder.close()
        held_s = time.monotonic() - locked_at
        assert up.wait(600) == 0, (tmp_path / "up.err").read_text()[-3000:]
    finally:
        stop(up)
    run_id = _ends_identical(tmp_path, db, reference)
    faults = [f for f in stream.of("store_fault") if f["run_id"] == run_id]
    assert held_s > 3 * BUSY_S and len(faults) >= 2
    assert all(f["error"] == "OperationalError: database is locked" for f in faults)
    assert [f["retry_in_s"] for f in faults[:2]] == [0.5, 1.0]
    recovered = [r for r in stream.of("store_recovered") if r["run_id"] == run_id]
    assert recovered and recovered[0]["faults"] >= 2


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A 64 MiB tmpfs (mounting needs root: this machine and CI run as root)."""
    mount = tmp_path / "disk"
    mount.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs to fill needs root (the store-wrapper variant in "
                    "test_store_faults.py runs anyway)")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64m", "tmpfs", str(mount)],
                          capture_output=True, text=True, check=False)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({done.stderr.strip()}); the full SQLite "
                    "file of test_store_faults.py runs anyway")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def _fill(path: Path) -> int:
    """Write `path` until its disk is full; the bytes written."""
    fd, written = os.open(path, os.O_WRONLY | os.O_CREAT), 0
    try:
        for chunk in (1 << 20, 1 << 12, 1):
            block = b"\xff" * chunk
            while True:
                try:
                    written += os.write(fd, block)
                except OSError as err:
                    assert err.errno == errno.ENOSPC, err
                    break
    finally:
        os.close(fd)
    return written


def test_a_full_disk_pauses_the_run(tmp_path: Path, small_disk: Path) -> None:
    exp = write_experiment(tmp_path, **SLOW)
    reference = local_reference(exp)
    db, ballast = small_disk / "run.db", small_disk / "ballast"
    up, port = _up(tmp_path, db, exp)
    try:
        wait_for(lambda: committed_generations(db) >= 1, 600, "generation 0")
        stream = Stream(port)
        assert _fill(ballast) > 0
        try:
            _paused(stream, db, "the full disk")
        finally:
            ballast.unlink()
        assert up.wait(600) == 0, (tmp_path / "up.err").read_text()[-3000:]
    finally:
        stop(up)
    run_id = _ends_identical(tmp_path, db, reference)
    faults = [f for f in stream.of("store_fault") if f["run_id"] == run_id]
    assert {f["error"] for f in faults} <= {"OperationalError: database or disk is full",
                                            "OperationalError: disk I/O error"}
    assert [r for r in stream.of("store_recovered") if r["run_id"] == run_id]


def test_a_failed_run_fails_up_and_resumes_from_its_last_commit(tmp_path: Path) -> None:
    """The one worker killed mid-generation with --max-attempts 1: the run fails; `up
    --exit-when-done` exits 1. A second `up` leaves the failed run as it is, resumes it
    when asked (200, not 409), and it ends identical to an undisturbed run."""
    exp = write_experiment(tmp_path, **SLOW)
    reference = local_reference(exp)
    db, api, zenoh = tmp_path / "run.db", free_port(), f"tcp/127.0.0.1:{free_port()}"
    first = spawn("up", "--workers", "0", "--max-attempts", "1", "--db", str(db), "--zenoh",
                  zenoh, "--port", str(api), "--submit", str(exp), "--exit-when-done",
                  "--json", log=tmp_path / "up1")
    wait_for(lambda: api_serving(api), 120, "the API")  # before the run can start
    worker = spawn("worker", "--connect", zenoh, "--processes", "1", log=tmp_path / "worker")
    try:
        wait_for(lambda: committed_generations(db) >= 2, 600, "two generations")
        wait_for(lambda: jobs_held(api, worker) >= 1, 60, "the worker to hold a job")
        stop(worker, signal.SIGKILL)  # its jobs' only attempt is lost
        assert first.wait(120) == 1, (tmp_path / "up1.err").read_text()[-3000:]
    finally:
        stop(worker)
        stop(first)
    (summary,) = last_json(tmp_path / "up1.out")
    assert summary["status"] == "failed"
    assert "1 run(s) failed" in (tmp_path / "up1.err").read_text()
    run_id, committed = summary["run_id"], summary["generations"]
    assert 2 <= committed < SLOW["generations"]
    (tmp_path / "second").mkdir()
    second = Up(tmp_path / "second", "--workers", "1", db=db)
    try:
        failed = second.run(run_id)
        assert failed["status"] == "failed" and "JobFailedError" in failed["message"]
        resumed = second.http.post(f"/api/runs/{run_id}/resume")
        assert resumed.status_code == 200, resumed.text
        assert resumed.json()["status"] in ("queued", "running")
        assert second.wait(run_id)["status"] == "finished"
        log = second.log.with_suffix(".err").read_text()
    finally:
        second.close()
    assert f"from generation {committed + 1}" in log
    outcome = stored_outcome(db, run_id)
    assert outcome["best_fitness"] == reference["best_fitness"]
    assert outcome["population_sha256"] == reference["population_sha256"]
    assert outcome["genome_sha256"] == reference["genome_sha256"]
