"""Real processes for service tests: `plumeforge up`, workers, a standalone router.

Every process is started with a bounded lifetime and killed in teardown.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import httpx
import yaml

PLUMEFORGE = [sys.executable, "-m", "plumeforge"]

TINY = {"name": "tiny", "algorithm": "g1", "environment": "stable", "start": "corner",
        "fitness": "F2", "evaluations": 2, "population": 60, "generations": 4, "seed": 3,
        "validation_instances": 4}


def free_port(host: str = "127.0.0.1") -> int:
    with socket.socket() as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def write_experiment(tmp: Path, **overrides: Any) -> Path:
    path = tmp / f"{overrides.get('name', 'tiny')}.yaml"
    path.write_text(yaml.safe_dump({**TINY, **overrides}))
    return path


def spawn(*args: str, log: Path) -> subprocess.Popen[bytes]:
    """Start `plumeforge args...` with stdout to log.out and stderr to log.err."""
    out = open(log.with_suffix(".out"), "wb")  # noqa: SIM115 - closed with the process
    err = open(log.with_suffix(".err"), "wb")  # noqa: SIM115
    return subprocess.Popen([*PLUMEFORGE, *args], stdout=out, stderr=err,
                            start_new_session=True)


def _signal(proc: subprocess.Popen[bytes], sig: int) -> None:
    """To its whole process group when it leads one (start_new_session), else to it."""
    with contextlib.suppress(ProcessLookupError):
        if os.getpgid(proc.pid) == proc.pid:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)


def stop(proc: subprocess.Popen[bytes], sig: int = signal.SIGTERM, timeout: float = 30) -> int:
    """`sig` (a worker finishes or returns its jobs), then SIGKILL after `timeout` s."""
    if proc.poll() is None:
        _signal(proc, sig)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            _signal(proc, signal.SIGKILL)
            proc.wait(10)
    return int(proc.returncode)


def wait_for(predicate: Any, timeout: float, what: str) -> None:
    end = time.time() + timeout
    while time.time() < end:
        if predicate():
            return
        time.sleep(0.2)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def committed_generations(db: Path) -> int:
    """Generations committed so far (read-only; WAL lets us read while the coordinator writes)."""
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
            row = con.execute("SELECT COUNT(*) FROM generations").fetchone()
            return int(row[0])
    except sqlite3.Error:
        return 0


def individuals_per_generation(db: Path) -> dict[int, tuple[int, int]]:
    """generation → (rows, distinct indices) in the individuals table."""
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
        rows = con.execute("SELECT generation, COUNT(*), COUNT(DISTINCT \"index\") "
                           "FROM individuals GROUP BY generation").fetchall()
    return {int(g): (int(n), int(d)) for g, n, d in rows}


def cache_hits_per_generation(db: Path) -> dict[int, int]:
    """generation → the individuals the evaluation cache answered (no job evaluated them)."""
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
        rows = con.execute("SELECT generation, extra FROM generations").fetchall()
    return {int(g): int(json.loads(extra).get("cache_hits", 0)) for g, extra in rows}


def max_job_attempt(db: Path) -> int:
    """The highest attempt number any job reached (≥ 2: something was re-queued)."""
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
        return int(con.execute("SELECT MAX(attempt) FROM jobs").fetchone()[0] or 0)


def last_json(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.startswith("{")]


def local_reference(exp: str | Path | dict[str, Any]) -> dict[str, Any]:
    """The result of the plain ask → evaluate → tell loop (common.evolution.evolve, one
    process, here) for `exp` (a name, a YAML file or the experiment as a dict): an
    implementation independent of the coordinator's run loop. Computed once per
    experiment (its validated JSON) in a test process: the fault tests share one."""
    from common.config import ExperimentConfig, load_experiment

    config = (ExperimentConfig.model_validate(exp) if isinstance(exp, dict)
              else load_experiment(exp))
    return dict(_reference(config.model_dump_json()))


@functools.lru_cache(maxsize=8)
def _reference(exp_json: str) -> dict[str, Any]:
    from common.config import ExperimentConfig
    from common.evolution import LocalEvaluator, evolve, payload_sha256, population_sha256

    config = ExperimentConfig.model_validate_json(exp_json)
    with LocalEvaluator(config, 1) as evaluator:
        result = evolve(config, evaluator)
    return {"best_fitness": [h.best_fitness for h in result.history],
            "population_sha256": population_sha256(result.engine, result.state),
            "genome_sha256": payload_sha256(result.best)}


def stored_outcome(db: Path, run_id: str) -> dict[str, Any]:
    """A run's numbers as its store holds them, in `local_reference`'s terms: its status,
    per-generation best fitness and the hashes of its final population and best genome."""
    from common.config import ExperimentConfig
    from common.evolution import method_of, payload_sha256, population_sha256
    from services.store import open_store

    store = open_store(db)
    try:
        run = store.get_run(run_id)
        best = [g.best_fitness for g in store.list_generations(run_id)]
    finally:
        store.close()
    out: dict[str, Any] = {"status": run.status, "best_fitness": best}
    if run.engine_state is not None:
        engine = method_of(ExperimentConfig.model_validate(run.experiment))
        state = engine.loads(run.engine_state)
        out["population_sha256"] = population_sha256(engine, state)
        out["genome_sha256"] = payload_sha256(engine.best(state)[0])
    return out


class Up:
    """`plumeforge up` on free ports, with its API (on `tmp`/up.db unless `db` is given)."""

    def __init__(self, tmp: Path, *args: str, db: Path | None = None) -> None:
        self.port, self.endpoint = free_port(), f"tcp/127.0.0.1:{free_port()}"
        self.db, self.log = db or tmp / "up.db", tmp / "up"
        self.proc = spawn("up", "--db", str(self.db), "--zenoh", self.endpoint,
                          "--port", str(self.port), *args, log=self.log)
        self.http = httpx.Client(base_url=f"http://127.0.0.1:{self.port}", timeout=30)
        wait_for(self._healthy, 120, "the API")

    def _healthy(self) -> bool:
        assert self.proc.poll() is None, self.stderr()
        try:
            return self.http.get("/api/health").status_code == 200
        except httpx.HTTPError:
            return False

    def stderr(self) -> str:
        return self.log.with_suffix(".err").read_text()[-4000:]

    def workers(self) -> dict[str, Any]:
        return dict(self.http.get("/api/workers").json())

    def submit(self, experiment: dict[str, Any]) -> str:
        r = self.http.post("/api/runs", json=experiment)
        assert r.status_code == 201, r.text
        return str(r.json()["run_id"])

    def run(self, run_id: str) -> dict[str, Any]:
        return dict(self.http.get(f"/api/runs/{run_id}").json())

    def wait(self, run_id: str, timeout: float = 600) -> dict[str, Any]:
        wait_for(lambda: self.run(run_id)["status"] in ("finished", "failed", "cancelled"),
                 timeout, f"run {run_id} to end")
        return self.run(run_id)

    def best_fitness(self, run_id: str) -> list[float]:
        return [g["best_fitness"] for g in
                self.http.get(f"/api/runs/{run_id}/generations").json()]

    def close(self) -> None:
        self.http.close()
        stop(self.proc)


def api_serving(api_port: int) -> bool:
    """Whether `up`'s API answers on `api_port` (its process starts from a fork server that
    imports the API first: seconds after `up` itself)."""
    try:
        return httpx.get(f"http://127.0.0.1:{api_port}/api/health", timeout=5).is_success
    except httpx.HTTPError:
        return False


def jobs_held(api_port: int, worker: subprocess.Popen[bytes]) -> int:
    """Jobs in flight on the evaluating process that `plumeforge worker` spawned."""
    (pid,) = [p for p in children(worker.pid) if is_worker(p)]
    rows = httpx.get(f"http://127.0.0.1:{api_port}/api/workers", timeout=10).json()["workers"]
    return sum(w["jobs_in_flight"] for w in rows if f"-{pid}-" in w["worker_id"])


def children(pid: int) -> list[int]:
    """Processes whose parent is `pid` (from /proc)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def is_worker(pid: int) -> bool:
    try:
        return b"spawn_main" in Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False
