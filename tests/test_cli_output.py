"""What the commands print about a validation: the duration only when a search succeeded."""

from __future__ import annotations

from plumeforge.cli._output import validation_text


def test_validation_text_names_the_rate_the_instances_and_the_duration() -> None:
    assert validation_text({"success_rate": 0.8, "instances": 30, "median_duration_s": 212.5}) \
        == "success rate 80.0% on 30 instance(s), median duration 212.5 s"


def test_validation_text_without_a_success_says_so_instead_of_none() -> None:
    text = validation_text({"success_rate": 0.0, "instances": 10, "median_duration_s": None})
    assert text == "success rate 0.0% on 10 instance(s), no successful search"
    assert "None" not in text
