"""Method.outcome_error: every honest evaluation agrees with itself bit for bit, and any
change to a fitness, a term or the keys of its metrics is seen (the coordinator checks
every result so: services/coordinator/_dispatcher.py)."""

from __future__ import annotations

import math

import pytest

from common.config import ExperimentConfig
from common.controllers import fitness_of_terms
from common.evolution import Method, method_of


def _method(**fields: object) -> Method:
    return method_of(ExperimentConfig.model_validate(
        {"name": "checked", "environment": "stable", "start": "corner", "population": 10,
         "generations": 1, "seed": 4, **fields}))


@pytest.mark.parametrize("fields", [{"fitness": "F1", "evaluations": 2},
                                    {"fitness": "F2", "evaluations": 3},
                                    {"fitness": "F3", "evaluations": 1}])
def test_honest_tree_evaluations_agree_with_themselves(fields: dict[str, object]) -> None:
    method = _method(**fields)
    payloads = method.ask(method.init())
    for index, payload in enumerate(payloads[:6]):
        outcome = method.evaluate(payload, 0, index)
        assert method.outcome_error(outcome.fitness, outcome.metrics) == ""


def test_any_change_to_a_tree_result_is_seen() -> None:
    method = _method(fitness="F2", evaluations=3)
    outcome = method.evaluate(method.ask(method.init())[1], 0, 1)
    f, rows = outcome.fitness, outcome.metrics
    check = method.outcome_error
    assert "not the mean" in check(math.nextafter(f, 0.0), rows)  # one bit
    assert "not the mean" in check(f * 0.97, rows)
    lowered = [{**rows[0], "fitness": rows[0]["fitness"] * 0.97}, *rows[1:]]
    assert "evaluation 0: fitness" in check(f, lowered)
    # a term lowered and the fitness made to match its terms, but not the mean
    term = {**rows[1], "d_over_D": rows[1]["d_over_D"] * 0.5}
    term["fitness"] = fitness_of_terms(term, "F2")
    assert "not the mean" in check(f, [rows[0], term, rows[2]])
    assert "3 evaluations" in check(f, rows[:2])
    assert "keys" in check(f, [{**rows[0], "junk": 1.0}, *rows[1:]])
    missing = {k: v for k, v in rows[2].items() if k != "u"}
    assert "keys" in check(f, [*rows[:2], missing])


def test_detection_map_results_are_one_row_equal_to_the_fitness() -> None:
    method = _method(method="idb", population=10)
    outcome = method.evaluate(method.ask(method.init())[0], 0, 0)
    assert method.outcome_error(outcome.fitness, outcome.metrics) == ""
    rmse = outcome.fitness
    assert method.outcome_error(rmse * 0.97, outcome.metrics)
    assert method.outcome_error(rmse, [{"fitness": rmse, "rmse": rmse, "junk": 0.0}])
    assert method.outcome_error(rmse, [{"fitness": rmse, "rmse": rmse}] * 2)


@pytest.mark.parametrize("method_name", ["ei", "gpi"])
def test_honest_infotaxis_evaluations_agree_with_themselves(method_name: str) -> None:
    fields: dict[str, object] = {"method": method_name, "evaluations": 1}
    if method_name == "gpi":
        fields["infotaxis"] = {"df": 0.5, "r": 5.0, "tau": 200.0}
    method = _method(**fields)
    payload = method.ask(method.init())[0]
    outcome = method.evaluate(payload, 0, 0)
    assert method.outcome_error(outcome.fitness, outcome.metrics) == ""
    assert method.outcome_error(outcome.fitness * 0.97, outcome.metrics)
