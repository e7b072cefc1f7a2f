"""/api/events: a run's events come in the order the store committed them, and a stream
filtered by run carries that run's events only.

Every check is on the order and content of events, each wait is bounded and fails saying
what did arrive. How fast an event arrives is measured by bench/dashboard_latency.py, not
asserted here.
"""

from __future__ import annotations

import threading
from typing import Any

import httpx

from plumeforge.cli._client import sse_events
from tests.api.stack import Stack, experiment, wait_run

Event = tuple[str, dict[str, Any]]
TIMEOUT_S = 180.0


class Listener:
    """One subscription to /api/events, read on a thread until every run in `until` has a
    terminal run_status."""

    def __init__(self, stack: Stack, run_id: str | None = None) -> None:
        self.url, self.run_id = stack.url, run_id
        self.until: set[str] = set()
        self.events: list[Event] = []
        self.opened, self.done = threading.Event(), threading.Event()
        self.error: BaseException | None = None
        threading.Thread(target=self._read, daemon=True).start()
        assert self.opened.wait(30) or self.done.is_set(), "the stream never opened"
        assert self.error is None, self.error

    def _ended(self) -> bool:
        ended = {d["run_id"] for k, d in self.events if k == "run_status"
                 and d["status"] in ("finished", "cancelled", "failed")}
        return bool(self.until) and self.until <= ended

    def _read(self) -> None:
        try:
            for kind, data in sse_events(self.url, run_id=self.run_id, timeout_s=60):
                if kind == "open":
                    self.opened.set()
                    continue
                self.events.append((kind, data))
                if self._ended():
                    return
        except Exception as err:  # reported by wait()
            self.error = err
        finally:
            self.done.set()

    def wait(self, *run_ids: str) -> list[Event]:
        """The events until each of `run_ids` has ended (AssertionError after TIMEOUT_S)."""
        self.until.update(run_ids)
        if self._ended():  # already in: nothing else needs to arrive
            return list(self.events)
        ended = self.done.wait(TIMEOUT_S)
        got = [(k, d.get("run_id"), d.get("status", d.get("generation"))) for k, d in self.events]
        assert ended, f"no terminal run_status for {sorted(self.until)} in {TIMEOUT_S} s; got {got}"
        assert self.error is None, f"{self.error!r} after {got}"
        assert self._ended(), f"the stream ended early; got {got}"
        return list(self.events)


def _of(events: list[Event], run_id: str, kind: str) -> list[dict[str, Any]]:
    return [d for k, d in events if k == kind and d.get("run_id") == run_id]


def test_a_runs_events_come_in_commit_order(stack: Stack, client: httpx.Client) -> None:
    listener = Listener(stack)
    rid = client.post("/api/runs", json=experiment(name="streamed")).json()["run_id"]
    events = listener.wait(rid)
    stored = client.get(f"/api/runs/{rid}/generations").json()
    streamed = _of(events, rid, "generation")
    assert [g["generation"] for g in stored] == [0, 1, 2]
    assert [g["generation"] for g in streamed] == [0, 1, 2]
    for event, row in zip(streamed, stored, strict=True):  # the committed rows, as committed
        assert {k: event[k] for k in row} == row
    assert [e["committed_at"] for e in streamed] == sorted(e["committed_at"] for e in streamed)
    statuses = [d["status"] for d in _of(events, rid, "run_status")]
    assert statuses[0] == "running" and statuses[-1] == "finished", statuses
    mine = [(k, d.get("status", d.get("generation"))) for k, d in events
            if d.get("run_id") == rid]
    assert mine.index(("run_status", "running")) < mine.index(("generation", 0))
    assert mine.index(("generation", 2)) < mine.index(("run_status", "finished"))
    assert wait_run(client, rid)["status"] == "finished"


def test_a_stream_filtered_by_run_carries_only_that_run(stack: Stack,
                                                        client: httpx.Client) -> None:
    everything = Listener(stack)
    mine = client.post("/api/runs", json=experiment(name="mine", seed=9,
                                                    generations=20)).json()["run_id"]
    paused = client.post(f"/api/runs/{mine}/pause")  # nothing more of it until the resume
    assert paused.status_code == 200, f"could not pause {mine}: {paused.text}"
    held = wait_run(client, mine, until=("paused",))["generations_done"]
    filtered = Listener(stack, run_id=mine)
    # another run's whole life happens while the filtered stream is open
    other = client.post("/api/runs", json=experiment(name="other", seed=8)).json()["run_id"]
    assert wait_run(client, other)["status"] == "finished"
    assert client.post(f"/api/runs/{mine}/resume").status_code == 200
    seen = filtered.wait(mine)
    unfiltered = everything.wait(mine, other)
    assert _of(unfiltered, other, "generation"), "the other run emitted no generation"
    assert [d["status"] for d in _of(unfiltered, other, "run_status")][-1] == "finished"
    assert {d.get("run_id") for _, d in seen} <= {mine, None}  # None: worker events
    gens = [g["generation"] for g in _of(seen, mine, "generation")]
    # every generation after the pause, in order (one committed just before may trail in)
    assert gens and gens == list(range(gens[0], 20)) and gens[0] <= held < 20, (held, gens)
    assert [d["status"] for d in _of(seen, mine, "run_status")][-1] == "finished"
