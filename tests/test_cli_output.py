"""What the commands print: validations (the Wilson interval when the summary has it, the
duration only when a search succeeded), progress (off a terminal, a plain line per step)
and the listings of bundled configs."""

from __future__ import annotations

import json

import pytest
from statsmodels.stats.proportion import proportion_confint

from common.controllers import ValidationResult
from plumeforge.cli._output import generation_info, progress, validation_text


def test_validation_text_names_the_rate_the_instances_and_the_duration() -> None:
    assert validation_text({"success_rate": 0.8, "instances": 30, "median_duration_s": 212.5}) \
        == "success rate 80.0% on 30 instance(s), median duration 212.5 s"


def test_validation_text_gives_the_wilson_interval_of_the_summary() -> None:
    episodes = [{"success": 1.0}] * 8 + [{"success": 0.0}] * 2
    summary = ValidationResult(0.8, [200.0] * 8, 0.0, episodes).summary()
    assert summary["successes"] == 8
    low, high = proportion_confint(8, 10, method="wilson")
    assert (summary["success_ci_low"], summary["success_ci_high"]) == (low, high)
    assert validation_text(summary) == ("success rate 80.0% (95% CI 49–94%) on 10 "
                                        "instance(s), median duration 200.0 s")


def test_validation_text_without_a_success_says_so_instead_of_none() -> None:
    text = validation_text({"success_rate": 0.0, "instances": 10, "median_duration_s": None})
    assert text == "success rate 0.0% on 10 instance(s), no successful search"
    assert "None" not in text


def test_progress_off_a_terminal_prints_a_line_each_time_the_count_moves(
        capsys: pytest.CaptureFixture[str]) -> None:
    with progress("run r1", 3) as update:
        update(1, "best 0.5")
        update(1, "best 0.5")  # the same count again: no second line
        update(2, "")
        update(3, "best 0.25")
    assert capsys.readouterr().out.splitlines() == [
        "run r1: 1/3  best 0.5", "run r1: 2/3", "run r1: 3/3  best 0.25"]


def test_generation_info_reads_an_event_or_a_stored_generation() -> None:
    record = {"best_fitness": 0.61234, "mean_size": 41.25, "evaluations": 300, "seconds": 0.25}
    assert generation_info(record) == "best 0.6123, mean size 41.2, 1,200 evaluations/s"
    assert generation_info({**record, "best_fitness": None}).startswith("best -, ")


@pytest.mark.parametrize(("kind", "folder", "suffix"), [
    ("experiments", "experiments", ".yaml"), ("controllers", "controllers", ".txt"),
    ("environments", "environments", ".yaml"), ("campaigns", "campaigns", ".yaml")])
def test_listings_name_every_bundled_config_with_what_it_is(kind: str, folder: str,
                                                            suffix: str) -> None:
    from typer.testing import CliRunner

    from common.config import configs_dir
    from plumeforge.cli import build_app

    result = CliRunner().invoke(build_app(), [kind, "--json"])
    assert result.exit_code == 0, result.output
    items = json.loads(result.output)
    assert [i["name"] for i in items] == sorted(
        p.stem for p in configs_dir(folder).glob(f"*{suffix}"))
    assert all(i["description"] for i in items)  # every bundled file says what it is
    text = CliRunner().invoke(build_app(), [kind]).output.splitlines()
    assert len(text) == len(items) and text[0].startswith(items[0]["name"] + " ")


def test_a_controllers_description_is_its_first_sentence() -> None:
    from plumeforge.cli._listing_commands import bundled

    alg = next(i for i in bundled("controllers") if i["name"] == "alg_4_1")
    assert alg["description"] == ("Thesis Algorithm 4.1 (chapter 4): best strategy evolved by "
                                  "GPInfotaxis in the stable environment with the corner "
                                  "start region")


def test_up_logs_a_database_url_without_its_password() -> None:
    from plumeforge.cli._service_commands import _shown

    assert _shown("postgresql+psycopg://plume:s3cret@db.lab:5432/pf") == (
        "postgresql+psycopg://plume:***@db.lab:5432/pf")
    assert _shown("runs/plumeforge.db") == "runs/plumeforge.db"
