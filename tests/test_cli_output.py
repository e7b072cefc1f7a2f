"""What the commands print: validations (the duration only when a search succeeded) and
progress, which off a terminal is a plain line per step."""

from __future__ import annotations

import pytest

from plumeforge.cli._output import generation_info, progress, validation_text


def test_validation_text_names_the_rate_the_instances_and_the_duration() -> None:
    assert validation_text({"success_rate": 0.8, "instances": 30, "median_duration_s": 212.5}) \
        == "success rate 80.0% on 30 instance(s), median duration 212.5 s"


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
