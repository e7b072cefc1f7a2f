"""Every method runs to the end through the service: GP (in the other tests), GPI, EI
and IDB, each with its best-of-generation trajectories and its final validation."""

from __future__ import annotations

import httpx
import pytest

from tests.api.stack import wait_run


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
