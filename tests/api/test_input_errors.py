"""Inputs JSON cannot echo (NaN, ±Infinity) and integers beyond 64 bits: 422 naming the
field, never a 500, and the keep-alive connection stays usable.

All in-process (tests/api/inprocess.py): every answer here is the app's. The request after
each 422 still has to be answered; that was never a check of the connection itself (over a
socket, httpx opens a new one if the server closed it).
"""

from __future__ import annotations

from typing import Any

import httpx
import pytest

from tests.api.stack import experiment

HUGE = "99999999999999999999"  # > 2**64


@pytest.mark.parametrize(("path", "body", "loc", "echoed"), [
    ("/api/runs", '{"name": "x", "crossover_rate": NaN}', ["body", "crossover_rate"], "NaN"),
    ("/api/runs", '{"name": "x", "population": Infinity}', ["body", "population"], "Infinity"),
    ("/api/runs", '{"name": "x", "method": "gpi", "infotaxis": {"df": NaN, "r": 1, "tau": 1}}',
     ["body", "infotaxis", "df"], "NaN"),
    ("/api/runs/{rid}/validations", '{"instances": NaN}', ["body", "instances"], "NaN"),
    ("/api/runs/{rid}/validations", '{"generation": -Infinity}', ["body", "generation"],
     "-Infinity"),
])
def test_non_finite_numbers_are_422_naming_the_field(client: httpx.Client,
                                                     finished_run: dict[str, Any], path: str,
                                                     body: str, loc: list[str],
                                                     echoed: str) -> None:
    r = client.post(path.format(rid=finished_run["run_id"]), content=body,
                    headers={"content-type": "application/json"})
    assert r.status_code == 422, (r.status_code, r.text[:300])
    problem = next(p for p in r.json()["detail"] if p["loc"] == loc)
    assert problem["input"] == echoed, problem
    # the same keep-alive connection answers the next request
    assert client.get("/api/health").status_code == 200


@pytest.mark.parametrize(("path", "params", "loc"), [
    ("/api/runs/{rid}/generations", {"after": "9223372036854775807"}, ["query", "after"]),
    ("/api/runs/{rid}/generations", {"after": HUGE}, ["query", "after"]),
    ("/api/runs/{rid}/trajectories", {"generation": HUGE}, ["query", "generation"]),
    (f"/api/runs/{{rid}}/trajectories/best/{HUGE}/0", {}, ["path", "generation"]),
    (f"/api/runs/{{rid}}/trajectories/best/0/{HUGE}", {}, ["path", "index"]),
    (f"/api/runs/{{rid}}/generations/{HUGE}/best", {}, ["path", "generation"]),
    (f"/api/runs/{{rid}}/generations/0/individuals/{HUGE}", {}, ["path", "index"]),
    ("/api/runs", {"offset": HUGE}, ["query", "offset"]),
])
def test_integers_beyond_the_store_are_422(client: httpx.Client, finished_run: dict[str, Any],
                                           path: str, params: dict[str, str],
                                           loc: list[str]) -> None:
    r = client.get(path.format(rid=finished_run["run_id"]), params=params)
    assert r.status_code == 422, (path, params, r.status_code, r.text[:300])
    (problem,) = r.json()["detail"]
    assert problem["loc"] == loc and problem["type"] == "less_than_equal", problem
    assert client.get("/api/health").status_code == 200


def test_a_huge_generation_in_a_validation_body_is_422(client: httpx.Client,
                                                       finished_run: dict[str, Any]) -> None:
    r = client.post(f"/api/runs/{finished_run['run_id']}/validations",
                    content='{"generation": ' + HUGE + "}",
                    headers={"content-type": "application/json"})
    assert r.status_code == 422, r.text[:300]
    assert r.json()["detail"][0]["loc"] == ["body", "generation"]


def test_a_params_file_the_os_refuses_is_422(client: httpx.Client) -> None:
    r = client.post("/api/runs", json={"name": "x", "method": "gpi",
                                       "infotaxis": {"params_file": "p" * 300}})
    assert r.status_code == 422, r.text[:300]  # a file name too long for the OS
    (problem,) = r.json()["detail"]
    assert problem["loc"] == ["body", "infotaxis", "params_file"], problem
    assert "params_file" in problem["msg"], problem


def test_a_config_the_engine_refuses_is_422_not_a_failed_run(client: httpx.Client) -> None:
    r = client.post("/api/runs", json=experiment(name="all_elite", population=30, elite_size=30))
    if r.status_code == 201:  # the fault: accepted, and the run fails as it starts
        client.post(f"/api/runs/{r.json()['run_id']}/cancel")
    assert r.status_code == 422, r.text[:300]
    (problem,) = r.json()["detail"]
    assert problem["loc"] == ["body", "elite_size"] and problem["input"] == 30, problem
    assert "no room for variation" in problem["msg"], problem


@pytest.mark.parametrize(("path", "body", "loc", "kind"), [
    ("/api/runs", experiment(name="b", population=True), ["body", "population"], "int_type"),
    ("/api/runs", experiment(name="b", ga_mutation_rate=False), ["body", "ga_mutation_rate"],
     "float_type"),
    ("/api/runs", experiment(name="b", seed=True), ["body", "seed"], "int_type"),
    ("/api/runs", experiment(name="b", population=30.5), ["body", "population"], "int_type"),
    ("/api/runs", experiment(name="b", population="30"), ["body", "population"], "int_type"),
    ("/api/runs", experiment(name="b", method="gpi", infotaxis={"df": True, "r": 1, "tau": 1}),
     ["body", "infotaxis", "df"], "float_type"),
    ("/api/runs/{rid}/validations", {"instances": True}, ["body", "instances"], "int_type"),
    ("/api/runs/{rid}/validations", {"generation": False}, ["body", "generation"], "int_type"),
])
def test_a_boolean_is_no_number(client: httpx.Client, finished_run: dict[str, Any], path: str,
                                body: dict[str, Any], loc: list[str], kind: str) -> None:
    r = client.post(path.format(rid=finished_run["run_id"]), json=body)
    if r.status_code == 201:  # the fault: `true` taken as 1
        client.post(f"/api/runs/{r.json()['run_id']}/cancel")
    assert r.status_code == 422, (body, r.status_code, r.text[:300])
    problem = next(p for p in r.json()["detail"] if p["loc"] == loc)
    assert problem["type"] == kind, problem


def test_a_campaigns_numbers_are_strict_too(client: httpx.Client) -> None:
    r = client.post("/api/campaigns", json={"name": "b", "trials": True,
                                            "factors": {"algorithm": ["g1", "sgp"]}})
    assert r.status_code == 422 and "trials = True" in r.text, r.text[:300]
    r = client.post("/api/campaigns", json={"name": "b", "factors": {
        "algorithm": ["g1"]}, "set": {"population": True}})
    assert r.status_code == 422 and "population = True" in r.text, r.text[:300]


def test_an_integer_is_still_a_float(client: httpx.Client) -> None:
    """JSON's 1 for a rate of 1.0, as configs/*.yaml write them too."""
    r = client.post("/api/runs", json=experiment(name="ints", crossover_rate=1,
                                                 ga_mutation_rate=0, mutation_rate=0))
    assert r.status_code == 201, r.text[:300]
    assert r.json()["experiment"]["crossover_rate"] == 1.0
    client.post(f"/api/runs/{r.json()['run_id']}/cancel")


def test_no_validation_error_echoes_a_document_or_its_ctx(client: httpx.Client) -> None:
    """A missing field's `input` would be the whole body; a rule's `ctx` can carry anything
    (a JSON error carries the whole text it parsed)."""
    body = {"population": 30, "description": "a document the client sent" * 10}
    r = client.post("/api/runs", json=body)
    assert r.status_code == 422, r.text[:300]
    problems = r.json()["detail"]
    missing = next(p for p in problems if p["loc"] == ["body", "name"])
    assert missing["type"] == "missing" and missing["input"] is None, missing
    assert all(set(p) == {"loc", "msg", "type", "input"} for p in problems), problems
    r = client.post("/api/runs", json=experiment(name="x", crossover_rate=2))
    (problem,) = r.json()["detail"]
    assert problem["input"] == 2 and "ctx" not in problem, problem  # a scalar is echoed
    long = client.post("/api/runs", json=experiment(name="x", start="s" * 1000))
    assert all(len(str(p["input"])) <= 203 for p in long.json()["detail"]), long.text[:300]
