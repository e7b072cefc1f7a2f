"""`plumeforge evolve quick --local` and friends, run as a user runs them."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from tests.services.procs import local_reference

PLUMEFORGE = [sys.executable, "-m", "plumeforge"]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    # wide enough that rich's error box never wraps a long temporary path mid-name
    env = {**os.environ, "COLUMNS": "400"}
    return subprocess.run([*PLUMEFORGE, *args], capture_output=True, text=True, timeout=900,
                          env=env)


def last_json(proc: subprocess.CompletedProcess[str]) -> dict:
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_quick_evolution_is_reproducible_across_process_counts_and_beats_random_walk(
        tmp_path: Path) -> None:
    out = tmp_path / "best.txt"
    # the two runs and the plain loop's reference at once: most of each is waiting on the
    # others' processes or kernels (the kernels release the GIL)
    with ThreadPoolExecutor(3) as pool:
        runs = [pool.submit(run, "evolve", "quick", "--local", "--json", "--processes", "1",
                            "--save", str(out)),
                pool.submit(run, "evolve", "quick", "--local", "--json", "--processes", "2")]
        reference_job = pool.submit(local_reference, "quick")
        one, two = (last_json(r.result()) for r in runs)
        reference = reference_job.result()
    assert one["genome_sha256"] == two["genome_sha256"]
    assert one["best_fitness"] == two["best_fitness"]
    assert [h["best_fitness"] for h in one["history"]] == [h["best_fitness"]
                                                           for h in two["history"]]
    assert len(one["history"]) == 30
    # the evaluation cache answered some individuals; the same ones with 1 or 2 processes
    hits = [h["cache_hits"] for h in one["history"]]
    assert hits == [h["cache_hits"] for h in two["history"]] and sum(hits) > 0
    assert one["cache_hit_rate"] == round(sum(hits) / sum(h["evaluations"]
                                                           for h in one["history"]), 4)
    # the service's run loop behind --local gives what the plain ask/evaluate/tell loop gives
    assert one["population_sha256"] == reference["population_sha256"]
    assert one["genome_sha256"] == reference["genome_sha256"]
    baseline = last_json(run("validate", "random_walk", "--env", "stable",
                             "--start", "corner", "--json"))
    assert one["validation_success_rate"] >= 0.5
    assert one["validation_success_rate"] >= 3 * baseline["success_rate"]
    # the saved controller is a readable file that validates to the same success rate
    again = last_json(run("validate", str(out), "--json"))
    assert again["success_rate"] == one["validation_success_rate"]
    assert out.read_text().startswith("# evolved by plumeforge: quick")


def test_simulate_prints_the_outcome_and_writes_the_picture(tmp_path: Path) -> None:
    out = tmp_path / "run.png"
    proc = run("simulate", "alg_6_1", "--env", "stable", "--start", "border", "--robots", "3",
               "--seed", "2", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert sum(line.startswith("robot ") for line in proc.stdout.splitlines()) == 3
    assert "team: " in proc.stdout and out.stat().st_size > 20_000


def test_bad_inputs_name_the_problem(tmp_path: Path) -> None:
    bad = tmp_path / "bad.txt"
    bad.write_text("if SO() then\n  moveUpwind(d = 0.5)\n")
    proc = run("validate", str(bad))
    assert proc.returncode == 2 and "bad.txt:1" in proc.stderr
    proc = run("validate", "random_walk", "--start", "middle")
    assert proc.returncode == 2 and "middle" in proc.stderr and "corner" in proc.stderr
    proc = run("evolve", "quick")
    assert proc.returncode == 2 and "--local" in proc.stderr
    exp = tmp_path / "exp.yaml"
    exp.write_text("name: x\npopulation: 5\n")
    proc = run("evolve", str(exp), "--local")
    assert proc.returncode == 2 and "population = 5" in proc.stderr


def test_bench_eval_json_keys() -> None:
    result = last_json(run("bench", "eval", "--json", "--repeats", "1", "--episodes", "5"))
    for key in ("tree_stable_x_realtime", "tree_meandering_x_realtime",
                "tree_intermittent_x_realtime", "team10_meandering_x_realtime"):
        assert result[key] > 0


def test_a_gpinfotaxis_controller_validates_with_the_scenarios_ei_parameters() -> None:
    """Issue 20 item 8: `validate-controller alg_4_1` needed a Python-only PlumeModel."""
    from typer.testing import CliRunner

    from plumeforge.cli import build_app

    app, cli = build_app(), CliRunner(env={"COLUMNS": "400"})
    args = ["validate", "alg_4_1", "--env", "stable", "--start", "corner",
            "--instances", "2", "--json"]
    default = cli.invoke(app, args)
    assert default.exit_code == 0, default.output
    explicit = cli.invoke(app, [*args, "--infotaxis", "ei_stable_corner"])
    assert json.loads(default.output.splitlines()[-1]) == json.loads(
        explicit.output.splitlines()[-1])  # the default is the scenario's EI file
    assert 0.0 <= json.loads(default.output.splitlines()[-1])["success_rate"] <= 1.0
    missing = cli.invoke(app, [*args, "--infotaxis", "ei_nowhere"])
    assert missing.exit_code == 2 and "--infotaxis" in missing.output
    assert "unknown Infotaxis parameters file 'ei_nowhere'" in missing.output
