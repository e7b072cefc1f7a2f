"""A real `plumeforge up` (SQLite file, Zenoh, one worker, uvicorn) for the API tests."""

from __future__ import annotations

import os
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import yaml

from tests.services.procs import PLUMEFORGE, free_port, stop

SMALL = {"name": "small", "algorithm": "g1", "environment": "stable", "start": "corner",
         "fitness": "F2", "evaluations": 1, "population": 30, "generations": 3, "seed": 5,
         "validation_instances": 3}


@dataclass
class Stack:
    url: str
    port: int
    zenoh: str  # the coordinator's Zenoh endpoint, for extra workers
    db: Path
    log: Path
    proc: subprocess.Popen[bytes]

    def client(self, token: str | None = None) -> httpx.Client:
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        return httpx.Client(base_url=self.url, headers=headers, timeout=60)

    def stderr(self) -> str:
        return self.log.with_suffix(".err").read_text()[-4000:]


@contextmanager
def running_stack(tmp: Path, env: dict[str, str] | None = None,
                  workers: int = 1, db: str | None = None,
                  args: tuple[str, ...] = ()) -> Iterator[Stack]:
    """`plumeforge up` on free ports, on `db` (default: a SQLite file in `tmp`), with `args`
    added to its command line; waits for /api/health; SIGTERM at the end."""
    port = free_port()
    zenoh = f"tcp/127.0.0.1:{free_port()}"
    log = tmp / "up"
    out = open(log.with_suffix(".out"), "wb")  # noqa: SIM115 - closed with the process
    err = open(log.with_suffix(".err"), "wb")  # noqa: SIM115
    proc = subprocess.Popen([*PLUMEFORGE, "up", "--workers", str(workers), "--db",
                             db or str(tmp / "api.db"), "--zenoh", zenoh,
                             "--port", str(port), "--log-level", "WARNING", *args],
                            stdout=out, stderr=err, start_new_session=True,
                            env={**os.environ, **(env or {})})
    stack = Stack(f"http://127.0.0.1:{port}", port, zenoh, tmp / "api.db", log, proc)
    try:
        end = time.time() + 120
        while True:
            assert proc.poll() is None, f"up exited early:\n{stack.stderr()}"
            assert time.time() < end, f"API never answered:\n{stack.stderr()}"
            try:
                if httpx.get(f"{stack.url}/api/health", timeout=2).status_code == 200:
                    break
            except httpx.TransportError:
                time.sleep(0.2)
        yield stack
    finally:
        stop(proc)
        out.close()
        err.close()


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _cmdline(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def api_process(up: int) -> int | None:
    """The API's process: the child of up's fork server (multiprocessing's; up's other
    children are the spawned workers and multiprocessing's resource tracker)."""
    servers = [c for c in _children(up) if b"multiprocessing.forkserver" in _cmdline(c)]
    assert len(servers) <= 1, servers
    found = [c for s in servers for c in _children(s)]
    assert len(found) <= 1, found
    return found[0] if found else None


def experiment(**overrides: Any) -> dict[str, Any]:
    """The JSON form of a small experiment (what `plumeforge submit` posts)."""
    return {**SMALL, **overrides}


def write_yaml(tmp: Path, **overrides: Any) -> Path:
    path = tmp / f"{overrides.get('name', 'small')}.yaml"
    path.write_text(yaml.safe_dump(experiment(**overrides)))
    return path


def wait_run(client: httpx.Client, run_id: str, timeout: float = 300,
             until: tuple[str, ...] = ("finished", "cancelled", "failed")) -> dict[str, Any]:
    end = time.time() + timeout
    while time.time() < end:
        run: dict[str, Any] = client.get(f"/api/runs/{run_id}").json()
        if run["status"] in until:
            return run
        time.sleep(0.2)
    raise AssertionError(f"run {run_id} never reached {until}")


def finish_validation(client: httpx.Client, run_id: str, job: dict[str, Any],
                      timeout: float = 120) -> dict[str, Any]:
    """Poll a validation started over the API until it has finished (asserted)."""
    end = time.time() + timeout
    while job["status"] == "running":
        assert time.time() < end, f"validation {job['validation_id']} still running"
        time.sleep(0.2)
        job = client.get(f"/api/runs/{run_id}/validations/{job['validation_id']}").json()
    assert job["status"] == "finished", job
    return job
