"""The CLI client (submit, runs, watch, best, validate, workers) against the real stack."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

from tests.api.stack import Stack, write_yaml
from tests.services.procs import PLUMEFORGE


def _cli(stack: Stack, *args: str, ok: bool = True) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run([*PLUMEFORGE, *args], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PLUMEFORGE_URL": stack.url})
    if ok:
        assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def test_submit_watch_best_validate(stack: Stack, tmp_path: Path) -> None:
    path = write_yaml(tmp_path, name="from_cli", seed=11)
    rid = _cli(stack, "submit", str(path)).stdout.strip().splitlines()[-1]
    watched = _cli(stack, "watch", rid)  # a pipe, not a terminal: a line per generation
    lines = watched.stdout.splitlines()
    assert [line.split("  ")[0] for line in lines[:-1]] == [f"run {rid}: {g}/3" for g in (1, 2, 3)]
    assert all(" evaluations/s" in line for line in lines[:-1])
    assert lines[-1] == f"run {rid}: finished, 3 generation(s)"
    listed = json.loads(_cli(stack, "runs", "--json").stdout)
    assert {"run_id": rid, "status": "finished"}.items() <= next(
        r for r in listed if r["run_id"] == rid).items()
    assert rid in _cli(stack, "runs", "--status", "finished").stdout
    best = _cli(stack, "best", rid)
    assert best.stdout.startswith("# generation ") and "\n1 " in best.stdout
    best_json: dict[str, Any] = json.loads(_cli(stack, "best", rid, "--json").stdout)
    assert f"fitness {best_json['fitness']:.4f}" in best.stdout
    result = json.loads(_cli(stack, "validate", rid, "--instances", "3",
                             "--json").stdout.splitlines()[-1])
    assert result["instances"] == 3 and 0.0 <= result["success_rate"] <= 1.0
    proc = _cli(stack, "validate", rid, "--instances", "3")
    low, high = result["success_ci_low"], result["success_ci_high"]  # its Wilson interval
    assert (f"success rate {result['success_rate']:.1%} (95% CI {100 * low:.0f}–"
            f"{100 * high:.0f}%) on 3 instance(s)") in proc.stdout
    assert f"validating the best of run {rid} on 3 instance(s)" in proc.stderr  # not silent


def test_workers_and_errors(stack: Stack, tmp_path: Path) -> None:
    out = json.loads(_cli(stack, "workers", "--json").stdout)
    assert out["live_processes"] == 1
    assert "1 live process(es)" in _cli(stack, "workers").stdout
    missing = _cli(stack, "best", "nope", ok=False)
    assert missing.returncode == 1 and "error 404" in missing.stderr
    assert "run_id" in missing.stderr
    bad = _cli(stack, "submit", str(write_yaml(tmp_path, population=2)), ok=False)
    assert bad.returncode != 0 and "population" in bad.stderr
    nobody = subprocess.run([*PLUMEFORGE, "runs", "--url", "http://127.0.0.1:9"],
                            capture_output=True, text=True, timeout=60)
    assert nobody.returncode == 1 and "cannot reach" in nobody.stderr


def test_submit_gets_the_run_budget_check(stack: Stack, tmp_path: Path) -> None:
    path = write_yaml(tmp_path, name="astronomic_cli", population=100_000, generations=100_000,
                      evaluations=100)
    out = _cli(stack, "submit", str(path), ok=False)
    if out.returncode == 0:  # the fault: do not leave a 10^12-evaluation run on the worker
        with stack.client() as c:
            c.post(f"/api/runs/{out.stdout.strip().splitlines()[-1]}/cancel")
    assert out.returncode == 1 and "error 422" in out.stderr, out.stderr
    assert "max_run_evaluations" in out.stderr and "100000000" in out.stderr, out.stderr
