"""Validations, workers, environments, templates, the dashboard's files and the docs.

All in-process (tests/api/inprocess.py: the app over an in-process coordinator with one
worker thread); none is about the socket or the processes."""

from __future__ import annotations

import time
from typing import Any

import httpx
import numpy as np

from tests.api.inprocess import InProcessStack
from tests.api.stack import finish_validation


def test_validation_of_best_and_of_posted_text_agree(client: httpx.Client,
                                                     finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    r = client.post(f"/api/runs/{rid}/validations", json={"instances": 4})
    assert r.status_code == 202 and r.json()["status"] == "running"
    by_best = finish_validation(client, rid, r.json())["result"]
    assert by_best["instances"] == 4 and len(by_best["episodes"]) == 4
    assert by_best["success_rate"] == sum(e["success"] for e in by_best["episodes"]) / 4
    code = client.get(f"/api/runs/{rid}/best").json()["code_simplified"]
    r = client.post(f"/api/runs/{rid}/validations", json={"instances": 4, "controller": code})
    assert r.status_code == 202, r.text
    by_text = finish_validation(client, rid, r.json())["result"]
    assert by_text["episodes"] == by_best["episodes"]  # same controller, same instances
    listed = client.get(f"/api/runs/{rid}/validations").json()
    assert len(listed["stored"]) == 1 and listed["stored"][0]["instances"] == 3
    assert {j["validation_id"] for j in listed["requested"]} >= {r.json()["validation_id"]}


def test_validation_input_errors(client: httpx.Client, finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    r = client.post(f"/api/runs/{rid}/validations",
                    json={"controller": "1 flyToTheMoon()", "instances": 2})
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["body", "controller"]
    r = client.post(f"/api/runs/{rid}/validations", json={"instances": 0})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][-1] == "instances"
    r = client.post(f"/api/runs/{rid}/validations", json={"instances": 2, "colour": "red"})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][-1] == "colour"
    assert client.post("/api/runs/nope/validations", json={}).status_code == 404


def test_workers_live_with_throughput(client: httpx.Client, finished_run: dict[str, Any]) -> None:
    # worker rows are written every 2 s (the coordinator's flusher): wait for one write
    end = time.monotonic() + 10
    while True:
        out = client.get("/api/workers").json()
        live = [w for w in out["workers"] if w["live"]]
        if (live and live[0]["evaluations"] > 0) or time.monotonic() > end:
            break
        time.sleep(0.2)
    assert out["live_processes"] == len(live) == 1  # one worker (a thread, in-process)
    assert live[0]["evaluations"] > 0  # the finished run's evaluations
    assert out["jobs_in_flight"] == sum(w["jobs_in_flight"] for w in out["workers"])
    assert client.get("/api/workers", params={"live": True}).json()["workers"] == live


def test_environments_config_map_and_picture(client: httpx.Client) -> None:
    names = client.get("/api/environments").json()
    assert "stable" in names
    config = client.get("/api/environments/stable").json()
    assert config["name"] == "stable" and config["arena"]["width_m"] > 0
    m = client.get("/api/environments/stable/map", params={"seed": 1, "cell_m": 2.0}).json()
    ny, nx = m["shape"]
    assert nx == round(config["arena"]["width_m"] / 2.0) and len(m["mean_concentration"]) == ny
    assert 0.0 <= min(map(min, m["detection_frequency"])) <= max(
        map(max, m["detection_frequency"])) <= 1.0
    png = client.get("/api/environments/stable/plume.png", params={"seed": 1})
    assert png.headers["content-type"] == "image/png" and png.content[:4] == b"\x89PNG"
    assert client.get("/api/environments/stable/map", params={"cell_m": 0}).status_code == 422


def test_filaments_are_the_instance_tape(client: httpx.Client) -> None:
    from common.config import load_environment
    from common.sim import cached_instance

    tape = cached_instance(load_environment("wind_tunnel"), 2).tape
    f = client.get("/api/environments/wind_tunnel/filaments", params={"seed": 2}).json()
    assert f["frames"] == len(tape.offsets) - 1 and f["dt_s"] == tape.dt_s
    assert f["offsets"] == (tape.offsets - tape.offsets[0]).tolist()
    k = f["frames"] // 2
    a, b = f["offsets"][k], f["offsets"][k + 1]
    assert b > a
    assert np.allclose(f["x"][a:b], tape.fil_x[tape.offsets[k]:tape.offsets[k + 1]], atol=6e-4)
    assert np.allclose(f["r"][a:b], tape.fil_r[tape.offsets[k]:tape.offsets[k + 1]], atol=6e-4)
    every5 = client.get("/api/environments/wind_tunnel/filaments",
                        params={"seed": 2, "stride": 5}).json()
    assert every5["frames"] == len(range(0, f["frames"], 5))
    assert np.diff(every5["offsets"]).tolist() == np.diff(tape.offsets)[::5].tolist()
    bad = client.get("/api/environments/wind_tunnel/filaments", params={"stride": 0})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["query", "stride"]
    assert client.get("/api/environments/nowhere/filaments").status_code == 404


def test_experiment_templates(client: httpx.Client) -> None:
    from common.config import configs_dir

    listed = client.get("/api/experiments").json()
    names = sorted(p.stem for p in configs_dir("experiments").glob("*.yaml"))
    assert [t["name"] for t in listed] == names
    quick = client.get("/api/experiments/quick").json()
    assert (quick["population"], quick["generations"], quick["seed"]) == (200, 30, 1)
    assert next(t for t in listed if t["name"] == "quick")["population"] == 200
    missing = client.get("/api/experiments/nope")
    assert missing.status_code == 404 and "quick" in missing.json()["detail"][0]["msg"]


def test_dashboard_is_served_at_the_root(client: httpx.Client) -> None:
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert '<script type="module" src="app.js">' in page.text
    for asset, kind in (("app.js", "javascript"), ("chart.js", "javascript"),
                        ("replay.js", "javascript"), ("style.css", "text/css")):
        r = client.get(f"/{asset}")
        assert r.status_code == 200 and kind in r.headers["content-type"], asset
    assert client.get("/api/runs").status_code == 200  # the API still wins its paths


def test_health_version_and_docs(stack: InProcessStack, client: httpx.Client) -> None:
    assert client.get("/api/health").json()["status"] == "ok"
    assert client.get("/api/version").json()["plumeforge"]
    spec = client.get("/openapi.json").json()
    assert {"/api/runs", "/api/events", "/api/workers"} <= set(spec["paths"])
    assert "swagger" in client.get("/docs").text.lower()
