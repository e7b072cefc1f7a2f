"""Runs: create, list, get, control, delete.

In-process (tests/api/inprocess.py, on SQLite): all but the controls. On the real stack
(uvicorn + coordinator + Zenoh + a worker process + SQLite): pause, resume, cancel and
delete of a run in progress, which tests/services/test_coordinator_control.py names as the
Zenoh path of the controls it tests on the in-process transport.
"""

from __future__ import annotations

import sqlite3
import time
import zlib
from pathlib import Path
from typing import Any

import httpx
import numpy as np

from tests.api.stack import Stack, experiment, wait_run


def test_create_returns_201_and_the_run(client: httpx.Client) -> None:
    r = client.post("/api/runs", json=experiment(name="created"))
    assert r.status_code == 201, r.text
    run = r.json()
    assert len(run["run_id"]) == 12 and run["name"] == "created"
    assert run["experiment"]["population"] == 30
    assert wait_run(client, run["run_id"])["generations_done"] == 3


def test_list_filters_by_status_and_paginates(client: httpx.Client,
                                              finished_run: dict[str, Any]) -> None:
    everything = client.get("/api/runs").json()
    assert finished_run["run_id"] in [r["run_id"] for r in everything["runs"]]
    finished = client.get("/api/runs", params={"status": "finished"}).json()
    assert {r["status"] for r in finished["runs"]} == {"finished"}
    assert client.get("/api/runs", params={"status": "paused"}).json()["total"] == sum(
        r["status"] == "paused" for r in everything["runs"])
    page = client.get("/api/runs", params={"offset": 1, "limit": 1}).json()
    assert page["total"] == everything["total"] and len(page["runs"]) == min(
        1, everything["total"] - 1)
    if page["runs"]:
        assert page["runs"][0]["run_id"] == everything["runs"][1]["run_id"]


def test_tags_label_runs_and_filter_the_list(client: httpx.Client,
                                             finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    r = client.patch(f"/api/runs/{rid}", json={"tags": ["baseline", "g1", "baseline"]})
    assert r.status_code == 200, r.text
    assert r.json()["tags"] == ["baseline", "g1"] and r.json()["status"] == "finished"
    assert client.get(f"/api/runs/{rid}").json()["tags"] == ["baseline", "g1"]
    tagged = client.get("/api/runs", params={"tag": "g1"}).json()
    assert [x["run_id"] for x in tagged["runs"]] == [rid] and tagged["total"] == 1
    assert client.get("/api/runs", params={"tag": "nothing-has-it"}).json()["total"] == 0
    everything = client.get("/api/runs", params={"tag": ""}).json()  # empty: no filter
    assert everything["total"] == client.get("/api/runs").json()["total"] >= 1
    for body, field in (({"tags": ["two words"]}, ["body", "tags", 0]),
                        ({"tags": ["t"] * 17}, ["body", "tags"]),
                        ({"tags": ["a"], "name": "x"}, ["body", "name"]), ({}, ["body", "tags"])):
        bad = client.patch(f"/api/runs/{rid}", json=body)
        assert bad.status_code == 422, (body, bad.text)
        assert bad.json()["detail"][0]["loc"] == field, bad.text
    assert client.get(f"/api/runs/{rid}").json()["tags"] == ["baseline", "g1"]  # unchanged
    assert client.patch("/api/runs/ghost", json={"tags": []}).status_code == 404
    assert client.patch(f"/api/runs/{rid}", json={"tags": []}).json()["tags"] == []


def test_a_run_carries_its_stored_validation(client: httpx.Client,
                                             finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    stored = client.get(f"/api/runs/{rid}/validations").json()["stored"]
    assert len(stored) == 1
    shown = client.get(f"/api/runs/{rid}").json()["validation"]
    assert shown["generation"] == stored[0]["generation"]
    assert shown["success_rate"] == stored[0]["success_rate"]
    assert shown["instances"] == stored[0]["instances"] == len(stored[0]["episodes"])
    assert "episodes" not in shown and "durations_s" not in shown  # the list stays small
    listed = {x["run_id"]: x for x in client.get("/api/runs").json()["runs"]}
    assert listed[rid]["validation"] == shown
    queued = client.post("/api/runs", json=experiment(name="no-validation-yet")).json()
    assert queued["validation"] is None


def test_get_generations_and_incremental(client: httpx.Client,
                                         finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    assert client.get(f"/api/runs/{rid}").json()["status"] == "finished"
    gens = client.get(f"/api/runs/{rid}/generations").json()
    assert [g["generation"] for g in gens] == [0, 1, 2]
    later = client.get(f"/api/runs/{rid}/generations", params={"after": 0}).json()
    assert later == gens[1:]
    assert finished_run["best_fitness"] == min(g["best_fitness"] for g in gens)


def test_individuals_best_and_code(client: httpx.Client, finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    best = client.get(f"/api/runs/{rid}/best").json()
    assert best["fitness"] == finished_run["best_fitness"]
    assert best["code"].startswith("1 ") and best["code_simplified"]
    assert len(best["code_simplified"].splitlines()) <= len(best["code"].splitlines())
    assert len(best["genome"]["sym"]) == best["size"]
    assert best["metrics"] and "fitness" in best["metrics"][0]
    g1 = client.get(f"/api/runs/{rid}/generations/1/individuals").json()
    assert [i["index"] for i in g1] == list(range(len(g1)))
    gbest = client.get(f"/api/runs/{rid}/generations/1/best").json()
    assert gbest["fitness"] == min(i["fitness"] for i in g1)
    one = client.get(f"/api/runs/{rid}/generations/1/individuals/{gbest['index']}").json()
    assert one["genome"] == gbest["genome"]


def test_trajectories_json_and_binary_agree(client: httpx.Client,
                                            finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    listed = client.get(f"/api/runs/{rid}/trajectories").json()
    kinds = {(t["kind"], t["generation"]) for t in listed}
    assert {("best", 0), ("best", 1), ("best", 2), ("validation", 2)} <= kinds
    as_json = client.get(f"/api/runs/{rid}/trajectories/validation/2/1").json()
    raw = client.get(f"/api/runs/{rid}/trajectories/validation/2/1",
                     params={"format": "binary"})
    shape = tuple(int(s) for s in raw.headers["x-trajectory-shape"].split(","))
    points = np.frombuffer(zlib.decompress(raw.content), dtype="<f4").reshape(shape)
    assert list(shape) == as_json["shape"] and shape[2] == 3
    np.testing.assert_array_equal(points, np.array(as_json["points"], dtype=np.float32))


def test_unknown_ids_are_404_naming_the_field(client: httpx.Client,
                                              finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    for path, field in [("/api/runs/nope", "run_id"), ("/api/runs/nope/generations", "run_id"),
                        (f"/api/runs/{rid}/generations/7/best", "generation"),
                        (f"/api/runs/{rid}/generations/0/individuals/999", "index"),
                        (f"/api/runs/{rid}/trajectories/best/0/5", "index"),
                        (f"/api/runs/{rid}/validations/nope", "validation_id"),
                        ("/api/environments/nowhere", "name")]:
        r = client.get(path)
        assert r.status_code == 404, (path, r.text)
        assert r.json()["detail"][0]["loc"][-1] == field, (path, r.text)
    assert client.post("/api/runs/nope/pause").status_code == 404
    assert client.delete("/api/runs/nope").status_code == 404


def test_bad_bodies_are_422_naming_field_value_and_rule(client: httpx.Client) -> None:
    r = client.post("/api/runs", json=experiment(population=3, environment="mars"))
    assert r.status_code == 422
    problems = {p["loc"][-1]: p for p in r.json()["detail"]}
    assert problems["population"]["input"] == 3 and "10" in problems["population"]["msg"]
    r = client.post("/api/runs", json=experiment(environment="mars"))
    assert r.status_code == 422
    (problem,) = r.json()["detail"]
    assert problem["loc"] == ["body", "environment"] and problem["input"] == "mars"
    assert "stable" in problem["msg"]  # what is allowed
    r = client.post("/api/runs", json=experiment(start="moon"))
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "start"]
    r = client.post("/api/runs", json=[1, 2])
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][0] == "body"
    r = client.post("/api/runs", content=b"{not json", headers={"content-type":
                                                                 "application/json"})
    assert r.status_code == 422
    r = client.get("/api/runs", params={"status": "sleeping"})
    assert r.status_code == 422 and r.json()["detail"][0]["input"] == "sleeping"
    assert client.get("/api/runs", params={"limit": 0}).status_code == 422


def _rows(db: Path, table: str, run_id: str) -> int:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
        return int(con.execute(f"SELECT COUNT(*) FROM {table} WHERE run_id = ?",
                               (run_id,)).fetchone()[0])


def test_pause_resume_cancel_delete_and_409s(real_stack: Stack, real_client: httpx.Client,
                                             real_finished_run: dict[str, Any]) -> None:
    """On the real stack: the controls' way over Zenoh to a worker process (the in-process
    transport's is tests/services/test_coordinator_control.py's)."""
    stack, client, finished_run = real_stack, real_client, real_finished_run
    long = client.post("/api/runs", json=experiment(name="long", generations=400)).json()
    rid = long["run_id"]
    end = time.time() + 120
    while client.get(f"/api/runs/{rid}").json()["generations_done"] < 1:
        assert time.time() < end
        time.sleep(0.1)
    r = client.delete(f"/api/runs/{rid}")
    assert r.status_code == 409 and "cancel it first" in r.json()["detail"][0]["msg"]
    assert client.post(f"/api/runs/{rid}/resume").status_code == 409  # running, not paused
    paused = client.post(f"/api/runs/{rid}/pause")
    assert paused.status_code == 200 and paused.json()["status"] == "paused"
    done = paused.json()["generations_done"]
    assert client.post(f"/api/runs/{rid}/pause").status_code == 409
    time.sleep(0.5)
    assert client.get(f"/api/runs/{rid}").json()["generations_done"] == done
    resumed = client.post(f"/api/runs/{rid}/resume")
    assert resumed.status_code == 200 and resumed.json()["status"] in ("queued", "running")
    cancelled = client.post(f"/api/runs/{rid}/cancel")
    assert cancelled.status_code == 200 and cancelled.json()["status"] == "cancelled"
    assert client.post(f"/api/runs/{rid}/cancel").status_code == 409
    fin = finished_run["run_id"]
    assert client.post(f"/api/runs/{fin}/pause").status_code == 409
    assert client.post(f"/api/runs/{fin}/cancel").status_code == 409
    assert _rows(stack.db, "generations", rid) >= 1
    assert client.delete(f"/api/runs/{rid}").status_code == 204
    assert client.get(f"/api/runs/{rid}").status_code == 404
    assert client.get(f"/api/runs/{rid}/generations").status_code == 404
    assert client.delete(f"/api/runs/{rid}").status_code == 404
    assert _rows(stack.db, "runs", rid) == _rows(stack.db, "generations", rid) == 0
    assert _rows(stack.db, "individuals", rid) == 0
    assert rid not in [r["run_id"] for r in client.get("/api/runs").json()["runs"]]
