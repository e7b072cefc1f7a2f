"""The gp-benchmark command: per-trial lines, shared seeds and the final medians line."""

from __future__ import annotations

import json
import statistics

from typer.testing import CliRunner

from plumeforge.cli import build_app

app = build_app()


def _run(*args: str) -> list[dict]:
    result = CliRunner().invoke(app, ["gp-benchmark", *args])
    assert result.exit_code == 0, result.output
    return [json.loads(line) for line in result.output.splitlines()]


def test_json_output_has_trials_and_medians() -> None:
    lines = _run("--problem", "koza1", "--algorithm", "gr", "--trials", "3",
                 "--generations", "2", "--population", "40", "--seed", "5", "--json")
    trials, summary = lines[:-1], lines[-1]
    assert [t["seed"] for t in trials] == [5, 6, 7]
    assert summary["median_best_train"] == statistics.median(t["best_train"] for t in trials)
    assert summary["median_best_test"] == statistics.median(t["best_test"] for t in trials)
    assert summary["median_mean_final_size"] == statistics.median(
        t["mean_final_size"] for t in trials)


def test_same_seed_same_results_across_invocations() -> None:
    args = ("--problem", "santa_fe", "--algorithm", "sgp", "--trials", "2", "--generations",
            "2", "--population", "30", "--seed", "1", "--json")
    strip = [{k: v for k, v in t.items() if k != "wall_s"} for t in _run(*args)[:-1]]
    again = [{k: v for k, v in t.items() if k != "wall_s"} for t in _run(*args)[:-1]]
    assert strip == again
    assert all(t["best_test"] is None for t in strip)


def test_unknown_problem_is_a_usage_error() -> None:
    result = CliRunner().invoke(app, ["gp-benchmark", "--problem", "quartic"])
    assert result.exit_code == 2
    assert "koza1" in result.output
