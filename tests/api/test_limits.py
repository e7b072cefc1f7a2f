"""Request limits: the body size (413, counted as it streams), string lengths and a run's
evaluation budget (422), with their defaults on the session stack and set by env vars on
a second stack (no workers: nothing it accepts is evaluated).

In-process (tests/api/inprocess.py): the session stack and the env-var stack (its Settings
read PLUMEFORGE_* as `plumeforge up` does). On the session's real `plumeforge up` (``real_stack``,
defaults): the two 64 MiB bodies streamed over the socket, refused on the declared
Content-Length and while a chunked body streams in. What they check is how much of the body
crossed the socket before the 413 closed the connection; starlette's TestClient has no
socket: at the app's first receive() it reads the whole body (all 64 MiB of the chunked one),
and one the app never asks for is never read.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.api.inprocess import InProcessStack, inprocess_stack
from tests.api.stack import Stack, api_process, experiment

MiB = 1024 * 1024
SMALL_BODY, SMALL_BUDGET, SMALL_CAMPAIGN = 65_536, 5_000, 10  # the limits stack's settings


@pytest.fixture(scope="module")
def limited() -> Iterator[InProcessStack]:
    env = {"PLUMEFORGE_MAX_BODY_BYTES": str(SMALL_BODY),
           "PLUMEFORGE_MAX_RUN_EVALUATIONS": str(SMALL_BUDGET),
           "PLUMEFORGE_MAX_CAMPAIGN_RUNS": str(SMALL_CAMPAIGN)}
    with inprocess_stack(env=env, workers=0) as s:
        yield s


@pytest.fixture
def wire_client(real_stack: Stack) -> Iterator[httpx.Client]:
    """The session's real `plumeforge up` (default limits), for the bodies that must be
    refused before they have crossed the socket."""
    with real_stack.client() as c:
        yield c


class Streamed:
    """A valid experiment JSON of `total` bytes (a long description), produced lazily; counts
    what the client was allowed to send before the server answered."""

    def __init__(self, total: int, name: str = "huge") -> None:
        self.head = json.dumps(experiment(name=name))[:-1].encode() + b', "description": "'
        self.tail = b'"}'
        self.total = total
        self.sent = 0

    def __iter__(self) -> Iterator[bytes]:
        yield self.head
        self.sent = len(self.head)
        left = self.total - len(self.head) - len(self.tail)
        while left > 0:
            piece = b"x" * min(64 * 1024, left)
            left -= len(piece)
            self.sent += len(piece)
            yield piece
        self.sent += len(self.tail)
        yield self.tail


def _too_large(r: httpx.Response, limit: int) -> None:
    assert r.status_code == 413, (r.status_code, r.text[:300])
    assert r.headers["content-type"] == "application/json"
    (problem,) = r.json()["detail"]
    assert problem["loc"] == ["body"] and problem["type"] == "too_large", problem
    assert str(limit) in problem["msg"] and "max_body_bytes" in problem["msg"], problem
    assert "PLUMEFORGE_MAX_BODY_BYTES" in problem["msg"], problem


def _names(client: httpx.Client) -> list[str]:
    return [r["name"] for r in client.get("/api/runs", params={"limit": 1000}).json()["runs"]]


def test_a_declared_length_over_1_mib_is_413_unread(wire_client: httpx.Client) -> None:
    body = Streamed(64 * MiB, name="declared_huge")
    r = wire_client.post("/api/runs", content=iter(body), headers={
        "content-type": "application/json", "content-length": str(body.total)})
    _too_large(r, MiB)
    assert body.sent < 16 * MiB, body.sent  # refused on the header, not after reading
    assert "declared_huge" not in _names(wire_client)
    assert wire_client.get("/api/health").status_code == 200


def test_a_chunked_body_over_1_mib_is_413_while_streaming(wire_client: httpx.Client) -> None:
    body = Streamed(64 * MiB, name="chunked_huge")
    r = wire_client.post("/api/runs", content=iter(body),
                         headers={"content-type": "application/json"})
    assert r.request.headers.get("transfer-encoding") == "chunked"
    _too_large(r, MiB)
    assert body.sent < 16 * MiB, body.sent  # the server stopped reading near 1 MiB
    assert "chunked_huge" not in _names(wire_client)


def test_a_body_under_the_limit_is_read(client: httpx.Client) -> None:
    r = client.post("/api/runs", json={"instances": 3, "pad": "x" * (MiB // 2)})
    assert r.status_code == 422  # read and validated, not refused for its size


@pytest.mark.parametrize(("where", "body", "loc"), [
    ("body", {"description": "d" * 2001}, ["body", "description"]),
    ("body", {"environment": "e" * 65}, ["body", "environment"]),
    ("body", {"start": "s" * 65}, ["body", "start"]),
    ("body", {"infotaxis": {"params_file": "p" * 1025}}, ["body", "infotaxis", "params_file"]),
    ("query", {"name": "n" * 201}, ["query", "name"]),
])
def test_free_text_fields_of_a_run_are_bounded(client: httpx.Client, where: str,
                                               body: dict[str, Any], loc: list[str]) -> None:
    if where == "query":
        r = client.post("/api/runs", json=experiment(name="bounded"), params=body)
    else:
        r = client.post("/api/runs", json=experiment(name="bounded", **body))
    assert r.status_code == 422, r.text[:300]
    problem = next(p for p in r.json()["detail"] if p["loc"] == loc)
    assert problem["type"] == "string_too_long", problem


def test_posted_controller_text_and_ids_are_bounded(client: httpx.Client,
                                                    finished_run: dict[str, Any]) -> None:
    rid = finished_run["run_id"]
    r = client.post(f"/api/runs/{rid}/validations", json={"controller": "1 " * 50_001})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "controller"]
    assert r.json()["detail"][0]["type"] == "string_too_long"
    for path, loc in ((f"/api/runs/{'r' * 65}", ["path", "run_id"]),
                      (f"/api/runs/{rid}/validations/{'v' * 65}", ["path", "validation_id"]),
                      (f"/api/experiments/{'e' * 65}", ["path", "name"]),
                      (f"/api/environments/{'e' * 65}", ["path", "name"])):
        r = client.get(path)
        assert r.status_code == 422, (path, r.status_code)
        assert r.json()["detail"][0]["loc"] == loc and r.json()["detail"][0]["type"] == \
            "string_too_long", (path, r.text[:300])


def test_a_run_over_the_default_budget_is_422(client: httpx.Client) -> None:
    r = client.post("/api/runs", json=experiment(name="astronomic", population=100_000,
                                                 generations=100_000, evaluations=100))
    if r.status_code == 201:  # the fault: do not leave a 10^12-evaluation run on the worker
        client.post(f"/api/runs/{r.json()['run_id']}/cancel")
    assert r.status_code == 422, r.text[:300]
    (problem,) = r.json()["detail"]
    assert problem["loc"] == ["body"] and problem["type"] == "run_too_large", problem
    assert problem["input"] == {"population": 100_000, "generations": 100_000,
                                "evaluations": 100}
    assert "1000000000000" in problem["msg"] and "100000000" in problem["msg"], problem
    assert "max_run_evaluations" in problem["msg"], problem
    assert "PLUMEFORGE_MAX_RUN_EVALUATIONS" in problem["msg"], problem


def test_every_bundled_experiment_fits_the_default_budget() -> None:
    from common.config import configs_dir, load_experiment
    from services.api import Settings

    limit = Settings().max_run_evaluations
    budgets = {p.stem: (e := load_experiment(p.stem)).population * e.generations * e.evaluations
               for p in configs_dir("experiments").glob("*.yaml")}
    assert len(budgets) >= 30 and max(budgets.values()) == 150_000
    assert max(budgets.values()) * 100 <= limit


def test_limits_follow_their_env_vars(limited: InProcessStack) -> None:
    with limited.client() as c:
        r = c.post("/api/runs", json=experiment(name="padded", description="x" * 1000),
                   params={"name": "z"})
        assert r.status_code == 201, r.text  # a 1 KB body, 90 evaluations
        c.post(f"/api/runs/{r.json()['run_id']}/cancel")
        _too_large(c.post("/api/runs", content=b"[" + b" " * SMALL_BODY + b"]",
                          headers={"content-type": "application/json"}), SMALL_BODY)
        at = c.post("/api/runs", json=experiment(name="at_limit", population=50,
                                                 generations=100, evaluations=1))
        assert at.status_code == 201, at.text
        c.post(f"/api/runs/{at.json()['run_id']}/cancel")
        over = c.post("/api/runs", json=experiment(name="over", population=50, generations=101,
                                                   evaluations=1))
        assert over.status_code == 422, over.text
        msg = over.json()["detail"][0]["msg"]
        assert "5050" in msg and "5000" in msg and "PLUMEFORGE_MAX_RUN_EVALUATIONS" in msg, msg
        assert _names(c) == ["z", "at_limit"]


def _status_kib(pid: int, field: str) -> int:
    """A /proc/<pid>/status memory figure (VmRSS, VmHWM), in KiB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(f"{field}:"):
            return int(line.split()[1])
    raise AssertionError(f"no {field} in /proc/{pid}/status")


def test_a_campaign_of_a_million_cells_is_422_before_a_cell_is_built(
        real_stack: Stack) -> None:
    """Two factors of 1,000 levels: a 10 kB body asking for 10^6 cells. The size comes from
    the level counts; nothing is built, so the API's process stays small (it grew by GBs
    when every cell was built before the limit was checked)."""
    pid = api_process(real_stack.proc.pid)
    assert pid is not None
    Path(f"/proc/{pid}/clear_refs").write_text("5")  # the peak (VmHWM) starts again here
    before = _status_kib(pid, "VmRSS")
    body = {"name": "huge", "base": "quick", "trials": 1,
            "factors": {"population": list(range(10, 1010)),
                        "generations": list(range(1, 1001))}}
    assert len(json.dumps(body)) < 12_000
    with real_stack.client() as c:
        r = c.post("/api/campaigns", json=body)
        if r.status_code == 201:  # the fault: do not leave it running
            c.post(f"/api/campaigns/{r.json()['campaign_id']}/cancel")
    peak = _status_kib(pid, "VmHWM")
    assert r.status_code == 422, r.text[:300]
    (problem,) = r.json()["detail"]
    assert problem["type"] == "campaign_too_large", problem
    assert problem["input"] == {"cells": 1_000_000, "trials": 1}, problem
    assert "1000000" in problem["msg"] and "max_campaign_runs" in problem["msg"], problem
    assert "PLUMEFORGE_MAX_CAMPAIGN_RUNS" in problem["msg"], problem
    assert peak - before < 200 * 1024, (before, peak)  # KiB: less than 200 MB more


def test_a_campaigns_trials_count_transfer_cells_too(limited: InProcessStack) -> None:
    """cells × trials, transfer cells included (each of their trials is a validation):
    3 evolved + 1 transfer cells × 2 trials = 8 fit the limit of 10, × 3 trials do not."""
    body = {"name": "t", "base": "quick", "trials": 2,
            "set": {"population": 10, "generations": 1, "evaluations": 1},
            "factors": {"algorithm": ["g1", "sgp", "gr"]},
            "transfers": {"algorithm": {"T": {"from": "g1", "set": {"robots": 3}}}}}
    with limited.client() as c:
        r = c.post("/api/campaigns", json=body)
        assert r.status_code == 201, r.text[:300]
        c.post(f"/api/campaigns/{r.json()['campaign_id']}/cancel")
        r = c.post("/api/campaigns", json={**body, "trials": 3})
        assert r.status_code == 422, r.text[:300]
        (problem,) = r.json()["detail"]
        assert problem["type"] == "campaign_too_large", problem
        assert "3 evolved + 1 transfer cells × 3 trials = 12 trials" in problem["msg"], problem
        assert f"limit of {SMALL_CAMPAIGN}" in problem["msg"], problem
