"""The schema at /openapi.json says what the API does: its examples are accepted, every
status code a route returns is documented, 405s list the path's methods, and empty filters
(which the schema allows) mean "no filter".

All in-process (tests/api/inprocess.py): the schema and the answers are the app's."""

from __future__ import annotations

from typing import Any

import httpx

HTTP_METHODS = {"get", "put", "post", "delete", "options", "head", "patch", "trace"}


def _spec(client: httpx.Client) -> dict[str, Any]:
    spec: dict[str, Any] = client.get("/openapi.json").json()
    return spec


def _examples(operation: dict[str, Any]) -> list[Any]:
    """Request-body examples, in both the OpenAPI and the JSON Schema forms."""
    out: list[Any] = []
    for media in operation.get("requestBody", {}).get("content", {}).values():
        out += [e["value"] for e in media.get("examples", {}).values()]
        out += [media["example"]] if "example" in media else []
        schema = media.get("schema", {})
        out += schema.get("examples", []) + ([schema["example"]] if "example" in schema else [])
    return out


def test_every_documented_example_is_accepted(client: httpx.Client,
                                              finished_run: dict[str, Any]) -> None:
    spec, tried = _spec(client), []
    for path, item in spec["paths"].items():
        for method, operation in item.items():
            for example in _examples(operation):
                url = path.replace("{run_id}", finished_run["run_id"])
                r = client.request(method, url, json=example)
                assert 200 <= r.status_code < 300, (method, path, example, r.text[:300])
                tried.append((method, path))
                if path == "/api/runs":
                    client.post(f"/api/runs/{r.json()['run_id']}/cancel")
    assert ("post", "/api/runs") in tried and len(tried) >= 2, tried


EXPECTED = {
    ("post", "/api/runs"): {201, 401, 413, 422},
    ("get", "/api/runs"): {200, 422},
    ("get", "/api/runs/{run_id}"): {200, 404, 422},
    ("delete", "/api/runs/{run_id}"): {204, 401, 404, 409, 422},
    ("post", "/api/runs/{run_id}/pause"): {200, 401, 404, 409, 422},
    ("post", "/api/runs/{run_id}/resume"): {200, 401, 404, 409, 422},
    ("post", "/api/runs/{run_id}/cancel"): {200, 401, 404, 409, 422},
    ("get", "/api/runs/{run_id}/generations"): {200, 404, 422},
    ("get", "/api/runs/{run_id}/best"): {200, 404, 422},
    ("get", "/api/runs/{run_id}/generations/{generation}/best"): {200, 404, 422},
    ("get", "/api/runs/{run_id}/generations/{generation}/individuals"): {200, 404, 422},
    ("get", "/api/runs/{run_id}/generations/{generation}/individuals/{index}"): {200, 404, 422},
    ("get", "/api/runs/{run_id}/trajectories"): {200, 404, 422},
    ("get", "/api/runs/{run_id}/trajectories/{kind}/{generation}/{index}"): {200, 404, 422},
    ("post", "/api/runs/{run_id}/validations"): {202, 401, 404, 413, 422},
    ("get", "/api/runs/{run_id}/validations"): {200, 404, 422},
    ("get", "/api/runs/{run_id}/validations/{validation_id}"): {200, 404, 422},
    ("get", "/api/experiments/{name}"): {200, 404, 422},
    ("get", "/api/environments/{name}"): {200, 404, 422},
    ("get", "/api/environments/{name}/map"): {200, 404, 422},
    ("get", "/api/environments/{name}/filaments"): {200, 404, 422},
    ("get", "/api/environments/{name}/plume.png"): {200, 404, 422},
}


def test_the_status_codes_routes_return_are_documented(client: httpx.Client) -> None:
    paths = _spec(client)["paths"]
    missing = {(m, p): sorted(want - {int(c) for c in paths[p][m]["responses"]})
               for (m, p), want in EXPECTED.items()}
    assert {k: v for k, v in missing.items() if v} == {}
    for (m, p) in EXPECTED:  # every error status has the error body's schema
        for code, response in paths[p][m]["responses"].items():
            if int(code) >= 400:
                assert "application/json" in response["content"], (m, p, code)


def test_405_lists_the_methods_the_schema_lists(client: httpx.Client) -> None:
    spec = _spec(client)
    checked = 0
    for path, item in spec["paths"].items():
        declared = {m.upper() for m in item if m in HTTP_METHODS}
        url = path.replace("{kind}", "best").format_map({"run_id": "r", "generation": 0,
                                                        "index": 0, "validation_id": "v",
                                                        "name": "stable", "campaign_id": "c"})
        for method in sorted({"PUT", "PATCH", "OPTIONS", "GET", "POST", "DELETE"} - declared):
            r = client.request(method, url)
            assert r.status_code == 405, (method, path, r.status_code)
            allowed = {m.strip() for m in r.headers["allow"].split(",")} - {"HEAD", "OPTIONS"}
            assert allowed == declared, (method, path, r.headers["allow"])
            assert r.json()["detail"][0]["type"] == "method_not_allowed", r.text
            checked += 1
    assert checked >= 100


def test_empty_filters_mean_no_filter(client: httpx.Client,
                                      finished_run: dict[str, Any]) -> None:
    def ids(**params: str) -> set[str]:
        r = client.get("/api/runs", params=params)
        assert r.status_code == 200, r.text
        return {run["run_id"] for run in r.json()["runs"]}

    # runs an earlier test's campaign still submits may appear between the reads
    before, unfiltered, after = ids(), ids(status=""), ids()
    assert finished_run["run_id"] in before <= unfiltered <= after
    rid = finished_run["run_id"]
    every = client.get(f"/api/runs/{rid}/trajectories").json()
    r = client.get(f"/api/runs/{rid}/trajectories", params={"kind": ""})
    assert r.status_code == 200, r.text
    assert r.json() == every and len(every) >= 4
    spec = _spec(client)["paths"]
    for path, name in (("/api/runs", "status"), ("/api/runs/{run_id}/trajectories", "kind")):
        (param,) = [p for p in spec[path]["get"]["parameters"] if p["name"] == name]
        assert "empty" in param["description"], param  # the schema says so too
