"""`plumeforge campaign run smoke --local`, run as a user runs it: every trial evolved and
validated, rows paired by seed and equal to the runs they stand for, the report written
and written again from its raw results."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from common.campaign import load_campaign
from plumeforge.cli import build_app
from tests.test_cli_evolve import last_json, run

METRICS = ("success_rate", "median_duration_s", "best_fitness", "tree_size",
           "tree_size_intron_free", "evaluations_to_best")


@pytest.mark.slow
def test_smoke_campaign_runs_pairs_its_trials_and_reports(tmp_path: Path) -> None:
    out = tmp_path / "smoke"
    summary = last_json(run("campaign", "run", "smoke", "--local", "--processes", "1",
                            "--out", str(out), "--json"))
    assert summary["runs"] == 10 and summary["failed"] == 0
    rows = json.loads((out / "results.json").read_text())
    assert [(r["trial"], r["algorithm"]) for r in rows] == [
        (t, a) for t in range(5) for a in ("g1", "sgp")]
    assert [r["seed"] for r in rows] == [t for t in range(5) for _ in range(2)]
    for r in rows:
        assert r["status"] == "finished"
        assert 0.0 <= r["success_rate"] <= 1.0 and r["best_fitness"] > 0
        assert 0 < r["tree_size_intron_free"] <= r["tree_size"]
        assert 0 < r["evaluations_to_best"] <= r["evaluations"]
    assert max(r["success_rate"] for r in rows) >= 0.5  # the runs learned something

    # a row is the run it names: trial 3 of g1 evolved alone gives the same numbers
    smoke = load_campaign("smoke")
    trial = smoke.cells()[0].trial(smoke, 3)
    exp = tmp_path / "trial.yaml"
    exp.write_text(yaml.safe_dump(trial.model_dump(mode="json")))
    alone = last_json(run("evolve", str(exp), "--local", "--json", "--processes", "1"))
    (row,) = [r for r in rows if r["trial"] == 3 and r["algorithm"] == "g1"]
    assert alone["best_fitness"] == row["best_fitness"]
    assert alone["validation_success_rate"] == row["success_rate"]
    assert alone["best_size"] == row["tree_size"]

    table = pd.read_csv(out / "results.csv")
    assert len(table) == 10 and list(table["success_rate"]) == [r["success_rate"] for r in rows]
    stats = json.loads((out / "stats.json").read_text())
    assert [(s["comparison"], s["metric"]) for s in stats] == [("algorithm", m) for m in METRICS]
    assert all(s["levels"] == ["g1", "sgp"] and s["group"] == {"environment": "stable",
                                                               "start": "corner"}
               for s in stats)
    html = (out / "report.html").read_text()
    assert html.count("<svg") == len(METRICS) and "g1 vs sgp" in html

    # the report again from the raw results: the same statistics
    again = tmp_path / "again"
    proc = run("campaign", "report", str(out), "--out", str(again))
    assert proc.returncode == 0, proc.stderr
    assert json.loads((again / "stats.json").read_text()) == stats


def test_campaign_mistakes_are_named(tmp_path: Path) -> None:
    app, cli = build_app(), CliRunner(env={"COLUMNS": "400"})  # no wrapped error box
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nfactors: {algorithm: [g1, g7]}\n")
    result = cli.invoke(app, ["campaign", "run", str(bad), "--local"])
    assert result.exit_code == 2 and "algorithm = 'g7'" in result.output
    result = cli.invoke(app, ["campaign", "run", "smoke"])
    assert result.exit_code == 2 and "--local" in result.output
    result = cli.invoke(app, ["campaign", "report", str(tmp_path)])
    assert result.exit_code == 2 and "not a campaign report directory" in result.output


def test_a_gp_benchmark_campaign_runs_its_trials_as_run_trial_does(tmp_path: Path) -> None:
    from common.gp.benchmarks import run_trial

    config = tmp_path / "ch3.yaml"
    config.write_text("name: ch3tiny\nkind: gp_benchmark\n"
                      "base: {generations: 2, population: 20}\n"
                      "factors: {algorithm: [sgp, gh], problem: [santa_fe, koza1]}\n"
                      "trials: 3\ncompare: [{factor: algorithm, within: [problem]}]\n")
    out = tmp_path / "out"
    result = CliRunner().invoke(build_app(), ["campaign", "run", str(config), "--local",
                                              "--processes", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    rows = json.loads((out / "results.json").read_text())
    assert len(rows) == 3 * 4 and [r["seed"] for r in rows[:4]] == [0] * 4
    row = next(r for r in rows if (r["trial"], r["algorithm"], r["problem"]) == (2, "gh", "koza1"))
    alone = run_trial("koza1", "gh", 2, 20, 2, "chapter3")
    assert (row["best_train"], row["best_test"], row["best_size"]) == (
        alone.best_train, alone.best_test, alone.best_size)
    stats = json.loads((out / "stats.json").read_text())
    assert [(s["group"], s["metric"]) for s in stats[:2]] == [
        ({"problem": "santa_fe"}, "best_train"), ({"problem": "santa_fe"}, "best_test")]
    assert stats[0]["levels"] == ["sgp", "gh"] and stats[0]["n"] == 3
    proc = CliRunner().invoke(build_app(), ["campaign", "report", str(out)])
    assert proc.exit_code == 0, proc.output

    # the same trials analysed again with other statistics: only the levels asked for
    restats = tmp_path / "restats.yaml"
    restats.write_text(config.read_text().replace(
        "compare: [{factor: algorithm, within: [problem]}]",
        "normality: ks_raw\ncompare: [{factor: algorithm, levels: [gh, sgp], within: [problem],"
        " metrics: [best_size]}]"))
    again = tmp_path / "again"
    proc = CliRunner().invoke(build_app(), ["campaign", "report", str(out), "--out", str(again),
                                            "--statistics", str(restats)])
    assert proc.exit_code == 0, proc.output
    restated = json.loads((again / "stats.json").read_text())
    assert [(s["group"]["problem"], s["metric"], s["levels"], s["normality_test"])
            for s in restated] == [(p, "best_size", ["gh", "sgp"], "ks_raw")
                                   for p in ("santa_fe", "koza1")]
    assert json.loads((again / "results.json").read_text()) == rows
    other = tmp_path / "other.yaml"
    other.write_text(config.read_text().replace("[santa_fe, koza1]", "[santa_fe]"))
    proc = CliRunner(env={"COLUMNS": "400"}).invoke(
        build_app(), ["campaign", "report", str(out), "--statistics", str(other)])
    assert proc.exit_code == 2 and "--statistics" in proc.output
    assert "has other cells" in proc.output
