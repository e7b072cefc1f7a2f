"""Every method runs to the end through the service: GP (in the other tests), GPI, EI
and IDB, each with its best-of-generation trajectories and its final validation.

All in-process (tests/api/inprocess.py): the coordinator and the worker loop are the real
ones, the worker a thread on the in-process transport."""

from __future__ import annotations

import httpx
import pytest

from tests.api.stack import finish_validation, wait_run


@pytest.mark.parametrize("template", ["ei_short", "idb_short", "gpi_short"])
def test_method_runs_to_the_end_with_trajectories(client: httpx.Client, template: str) -> None:
    exp = client.get(f"/api/experiments/{template}").json()
    exp.update(population=10, generations=2, evaluations=1, validation_instances=2)
    r = client.post("/api/runs", json=exp, params={"name": f"method_{template}"})
    assert r.status_code == 201, r.text
    run = wait_run(client, r.json()["run_id"], timeout=300)
    assert run["status"] == "finished", run["message"]
    rid = run["run_id"]
    kinds = [(t["kind"], t["generation"]) for t in
             client.get(f"/api/runs/{rid}/trajectories").json()]
    assert sorted(k for k in kinds if k[0] == "best") == [("best", 0), ("best", 1)]
    assert kinds.count(("validation", 1)) == 2
    stored = client.get(f"/api/runs/{rid}/validations").json()["stored"]
    assert len(stored) == 1 and stored[0]["instances"] == 2
    assert 0.0 <= stored[0]["success_rate"] <= 1.0
    best = client.get(f"/api/runs/{rid}/best").json()
    assert best["fitness"] == pytest.approx(run["best_fitness"])
    if exp["method"] in ("ei", "idb"):  # a tuned Infotaxis robot: its three parameters
        assert best["code"].startswith("Infotaxis(Df = ") and len(best["genome"]["genes"]) == 3
    traj = client.get(f"/api/runs/{rid}/trajectories/best/1/0").json()
    assert len(traj["points"]) == traj["shape"][0] and traj["meta"]["instance_seed"] >= 0


def test_edited_infotaxis_parameters_validate_like_the_genome(client: httpx.Client) -> None:
    exp = client.get("/api/experiments/ei_short").json()
    exp.update(population=10, generations=1, evaluations=1, validation_instances=2)
    rid = client.post("/api/runs", json=exp, params={"name": "ei_editor"}).json()["run_id"]
    assert wait_run(client, rid, timeout=300)["status"] == "finished"
    best = client.get(f"/api/runs/{rid}/best").json()
    df, r, tau = best["genome"]["genes"]
    exact = f"Infotaxis(tau = {tau!r} s, Df = {df!r}, R = {r!r} /s)"  # any order, units optional

    def validated(body: dict[str, object]) -> dict[str, object]:
        job = client.post(f"/api/runs/{rid}/validations", json=body)
        assert job.status_code == 202, job.text
        return finish_validation(client, rid, job.json())["result"]

    by_text = validated({"instances": 3, "controller": exact})
    by_genome = validated({"instances": 3, "generation": 0})
    assert by_text["episodes"] == by_genome["episodes"]
    bad = client.post(f"/api/runs/{rid}/validations",
                      json={"instances": 3, "controller": "Infotaxis(Df = 0.5, R = -1, tau = 9)"})
    assert bad.status_code == 422
    detail = bad.json()["detail"][0]
    assert detail["loc"] == ["body", "controller"]
    assert "R = -1.0 must be a positive" in detail["msg"]


def test_methods_lists_each_method_with_its_own_parameters(client: httpx.Client) -> None:
    methods = {m["name"]: m for m in client.get("/api/methods").json()}
    assert {"gp", "gpi", "ei", "idb"} <= set(methods)
    assert set(methods["gp"]["parameters"]) == {"algorithm", "primitives", "mutation",
                                                "mutation_rate", "init_max_depth"}
    assert set(methods["ei"]["parameters"]) == {"ga_mutation_rate", "infotaxis"}
    assert methods["gpi"]["parameters"].keys() == methods["gp"]["parameters"].keys() | {
        "infotaxis"}
    assert methods["gp"]["parameters"]["algorithm"]["enum"] == ["sgp", "g1", "gr", "gh"]
    assert methods["ei"]["individual"] == "parameters" and methods["gp"]["individual"] == (
        "controller")
    shared = set(methods["gp"]["shared_parameters"])
    assert {"population", "generations", "fitness", "environment"} <= shared
    assert not shared & set(methods["gp"]["parameters"]) and "method" in shared
    # what the schema says is what the API takes: a value outside it is refused
    bad = client.post("/api/runs", json={"name": "x", "method": "gp", "algorithm": "g9"})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["body", "algorithm"]
