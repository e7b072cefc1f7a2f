"""What a validation's numbers carry: the Wilson interval of its success rate, one row per
instance, the random walk on the same instances beside it, the exact McNemar test between
two validations on the same N; a refused text starts nothing; requested validations outlive
the process (a real `plumeforge up` killed and started again on its SQLite file)."""

from __future__ import annotations

import json
import signal
from pathlib import Path
from typing import Any

import httpx
import pytest
from statsmodels.stats.contingency_tables import mcnemar
from statsmodels.stats.proportion import proportion_confint

from common.config import ExperimentConfig
from common.controllers import compile_controller, load_named_controller, validate
from common.evolution import method_of
from tests.api.stack import experiment, finish_validation, running_stack, wait_run
from tests.services.procs import stop


def _validated(client: httpx.Client, rid: str, **body: Any) -> dict[str, Any]:
    r = client.post(f"/api/runs/{rid}/validations", json=body)
    assert r.status_code == 202, r.text
    return finish_validation(client, rid, r.json())


def _random_walk(run: dict[str, Any], n: int) -> dict[str, Any]:
    """The random walk validated directly (common.controllers) on the run's scenario."""
    scenario = method_of(ExperimentConfig.model_validate(run["experiment"])).scenario
    ctl = compile_controller(*load_named_controller("random_walk"))
    record: dict[str, Any] = json.loads(json.dumps(validate(ctl, scenario, n).record()))
    return record


def test_interval_rows_and_baseline_of_a_requested_validation(
        client: httpx.Client, finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    result = _validated(client, rid, instances=7)["result"]
    n, k = result["instances"], result["successes"]
    assert n == 7 and len(result["episodes"]) == 7  # one row per instance
    assert k == sum(e["success"] for e in result["episodes"]) == result["success_rate"] * n
    low, high = proportion_confint(k, n, method="wilson")
    assert (result["success_ci_low"], result["success_ci_high"]) == pytest.approx(
        (max(0.0, low), min(1.0, high)), abs=1e-12)
    assert result["success_ci_low"] <= result["success_rate"] <= result["success_ci_high"]
    # the random walk on the same instances, as the library validates it
    direct = _random_walk(finished_run, 7)
    assert result["baseline"] == {"controller": "random_walk", **direct}
    assert len(direct["episodes"]) == 7


def test_the_stored_validation_lists_its_interval_baseline_and_generation(
        client: httpx.Client, finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    [stored] = client.get(f"/api/runs/{rid}/validations").json()["stored"]
    n = finished_run["experiment"]["validation_instances"]
    low, high = proportion_confint(stored["successes"], n, method="wilson")
    assert stored["success_ci_low"] == pytest.approx(max(0.0, low), abs=1e-12)
    assert stored["success_ci_high"] == pytest.approx(min(1.0, high), abs=1e-12)
    assert stored["baseline"]["episodes"] == _random_walk(finished_run, n)["episodes"]
    # the validated individual is GET .../best's: the same generation, where it was found
    best = client.get(f"/api/runs/{rid}/best").json()
    assert stored["best_generation"] == best["generation"]
    assert stored["generation"] == finished_run["generations_done"] - 1


def test_two_validations_on_the_same_instances_are_paired_by_exact_mcnemar(
        client: httpx.Client, finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    a = _validated(client, rid, instances=9)
    b = _validated(client, rid, instances=9, controller="moveUpwind(d = 0.75)")
    listed = client.get(f"/api/runs/{rid}/validations").json()
    [pair] = [c for c in listed["comparisons"]
              if (c["a"], c["b"]) == (a["validation_id"], b["validation_id"])]
    sa = [bool(e["success"]) for e in a["result"]["episodes"]]
    sb = [bool(e["success"]) for e in b["result"]["episodes"]]
    table = [[sum(x and y for x, y in zip(sa, sb, strict=True)),
              sum(x and not y for x, y in zip(sa, sb, strict=True))],
             [sum(y and not x for x, y in zip(sa, sb, strict=True)),
              sum(not (x or y) for x, y in zip(sa, sb, strict=True))]]
    assert [[pair["both"], pair["a_only"]], [pair["b_only"], pair["neither"]]] == table
    assert pair["mcnemar_p"] == pytest.approx(mcnemar(table, exact=True).pvalue, abs=1e-12)
    assert pair["b_minus_a"] == pytest.approx(
        b["result"]["success_rate"] - a["result"]["success_rate"])
    assert pair["instances"] == 9
    # validations on different N are never paired
    assert all(c["instances"] == len(next(
        j for j in listed["requested"] if j["validation_id"] == c["a"])["result"]["episodes"])
        for c in listed["comparisons"])


def test_a_refused_text_starts_no_validation(client: httpx.Client,
                                             finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    before = len(client.get(f"/api/runs/{rid}/validations").json()["requested"])
    r = client.post(f"/api/runs/{rid}/validations",
                    json={"instances": 2, "controller": "1 flyToTheMoon()"})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "controller"]
    assert len(client.get(f"/api/runs/{rid}/validations").json()["requested"]) == before


def test_requested_validations_survive_a_killed_api(tmp_path: Path) -> None:
    exp = experiment(name="restart", population=10, generations=1, validation_instances=2)
    with running_stack(tmp_path) as first, first.client() as c:
        rid = c.post("/api/runs", json=exp).json()["run_id"]
        assert wait_run(c, rid)["status"] == "finished"
        done = _validated(c, rid, instances=2)
        r = c.post(f"/api/runs/{rid}/validations", json={"instances": 30})
        assert r.status_code == 202, r.text
        running = r.json()
        job = c.get(f"/api/runs/{rid}/validations/{running['validation_id']}").json()
        assert job["status"] == "running"  # when the process dies
        stop(first.proc, signal.SIGKILL)
    with running_stack(tmp_path) as second, second.client() as c:
        listed = {j["validation_id"]: j
                  for j in c.get(f"/api/runs/{rid}/validations").json()["requested"]}
        assert listed[done["validation_id"]] == done  # kept as it was
        again = finish_validation(c, rid, listed[running["validation_id"]], timeout=300)
        assert again["created_at"] == running["created_at"]
        assert again["source"] == running["source"]
        assert len(again["result"]["episodes"]) == 30
