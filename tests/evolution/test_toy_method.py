"""A method added in one module (tests/evolution/toy_method.py) runs everywhere a built-in
one does: the config takes its name, the local loop evolves it, the coordinator's run loop
runs it over the in-process transport, and the API shows its view."""

from __future__ import annotations

from pathlib import Path

import pytest

from common.config import ExperimentConfig
from common.evolution import (
    METHODS,
    LocalEvaluator,
    evaluate_payload,
    evolve,
    method_class,
    method_of,
    population_sha256,
)
from tests.evolution.toy_method import NAMES, PickMethod

SMALL = {"name": "toy", "method": "pick", "environment": "stable", "start": "corner",
         "population": 10, "generations": 3, "evaluations": 1, "seed": 11,
         "validation_instances": 2}


def test_the_registry_and_the_config_know_the_new_method() -> None:
    assert METHODS["pick"] is PickMethod
    exp = ExperimentConfig.model_validate(SMALL)
    assert method_class(exp) is PickMethod
    with pytest.raises(ValueError, match="unknown method 'pock'; allowed: gp, ei, idb, gpi, "
                                         "pick"):
        ExperimentConfig.model_validate({**SMALL, "method": "pock"})


def test_the_local_loop_evolves_it_reproducibly() -> None:
    exp = ExperimentConfig.model_validate(SMALL)
    with LocalEvaluator(exp, 1) as evaluator:
        a = evolve(exp, evaluator)
    with LocalEvaluator(exp, 1) as evaluator:
        b = evolve(exp, evaluator)
    assert a.best["name"] in NAMES and len(a.history) == 3
    assert population_sha256(a.engine, a.state) == population_sha256(b.engine, b.state)
    # survivors are sorted by fitness and never get worse
    best = [s.best_fitness for s in a.history]
    assert best == sorted(best, reverse=True) and 0 <= best[-1] <= 3
    # what a worker computes for an individual is what the local loop computed
    method = method_of(exp)
    payload = method.ask(method.init())[0]
    assert evaluate_payload(method.exp_json, 0, 0, payload).fitness == method.evaluate(
        payload, 0, 0).fitness


def test_its_view_save_and_parse(tmp_path: Path) -> None:
    exp = ExperimentConfig.model_validate(SMALL)
    method = method_of(exp)
    view = method_class(exp).view(exp)
    assert view["name"] == "pick" and view["title"] == "PICK"
    assert view["code_views"] == ["plain"] and view["fitness_label"].startswith("fitness F2")
    assert method.parse(" alg_6_1 \n").op.tolist() == method.controller(
        {"name": "alg_6_1"}).op.tolist()
    with pytest.raises(ValueError, match="unknown controller 'nope'"):
        method.parse("nope")
    method.save(tmp_path / "best.json", {"name": "alg_6_2"}, 0.5, 1.0, "test")
    assert '"name": "alg_6_2"' in (tmp_path / "best.json").read_text()


def test_the_service_runs_it_and_the_api_shows_its_view() -> None:
    from fastapi.testclient import TestClient

    from plumeforge.local import local_coordinator
    from services.api import Settings, create_app

    exp = ExperimentConfig.model_validate(SMALL)
    with LocalEvaluator(exp, 1) as evaluator:
        local = evolve(exp, evaluator)
    with local_coordinator(workers=1) as coordinator, TestClient(
            create_app(Settings(), coordinator), base_url="http://127.0.0.1") as client:
        posted = client.post("/api/runs", json=SMALL)
        assert posted.status_code == 201, posted.text
        assert posted.json()["method"] == method_class(exp).view(exp)
        listed = {m["name"]: m for m in client.get("/api/methods").json()}
        assert listed["pick"]["parameters"] == {} and listed["pick"]["individual"] == (
            "controller")
        run = coordinator.wait(posted.json()["run_id"], timeout=120)
        assert run.status == "finished", run.message
        method = method_of(exp)
        state = method.loads(run.engine_state or b"")
        # the service's run loop and the local loop give the same population
        assert population_sha256(method, state) == population_sha256(local.engine, local.state)
        best = client.get(f"/api/runs/{run.run_id}/best").json()
        assert best["code"] == best["code_simplified"] == local.best["name"]
        (validation,) = client.get(f"/api/runs/{run.run_id}/validations").json()["stored"]
        assert 0 <= validation["success_rate"] <= 1
