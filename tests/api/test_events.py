"""/api/events: a generation event reaches a subscriber within 1 s of its commit."""

from __future__ import annotations

import threading
import time
from typing import Any

import httpx

from services._client import sse_events
from tests.api.stack import Stack, experiment, wait_run


def test_generation_events_arrive_within_one_second(stack: Stack,
                                                    client: httpx.Client) -> None:
    got: list[tuple[float, str, dict[str, Any]]] = []
    subscribed = threading.Event()

    def listen() -> None:
        for kind, data in sse_events(stack.url, timeout_s=60):
            if kind == "open":
                subscribed.set()
                continue
            got.append((time.time(), kind, data))
            if kind == "run_status" and data["status"] == "finished":
                return

    t = threading.Thread(target=listen, daemon=True)
    t.start()
    assert subscribed.wait(30)
    rid = client.post("/api/runs", json=experiment(name="streamed")).json()["run_id"]
    wait_run(client, rid)
    t.join(30)
    committed = {g["generation"]: g["committed_at"]
                 for g in client.get(f"/api/runs/{rid}/generations").json()}
    arrivals = {d["generation"]: at for at, kind, d in got
                if kind == "generation" and d["run_id"] == rid}
    assert sorted(arrivals) == [0, 1, 2]
    for generation, at in arrivals.items():
        assert at - committed[generation] < 1.0, (generation, at - committed[generation])
    statuses = [d["status"] for _, kind, d in got if kind == "run_status" and d["run_id"] == rid]
    assert statuses[0] == "running" and statuses[-1] == "finished"


def test_events_filtered_by_run(stack: Stack, client: httpx.Client) -> None:
    other = client.post("/api/runs", json=experiment(name="other", seed=8)).json()["run_id"]
    mine = client.post("/api/runs", json=experiment(name="mine", seed=9)).json()["run_id"]
    seen: list[str] = []
    for kind, data in sse_events(stack.url, run_id=mine, timeout_s=60):
        if kind == "open":  # subscribed after both started: mine may be done already
            if client.get(f"/api/runs/{mine}").json()["status"] == "finished":
                break
        elif "run_id" in data:
            seen.append(data["run_id"])
            if kind == "run_status" and data["status"] == "finished":
                break
    wait_run(client, other)
    assert other not in seen
    assert set(seen) <= {mine}
