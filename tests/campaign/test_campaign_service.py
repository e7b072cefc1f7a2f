"""A campaign over REST on real processes: `up` (SQLite, Zenoh router), two workers,
the coordinator and a worker killed with -9 mid-way, and the same per-trial results as
`campaign run --local`."""

from __future__ import annotations

import json
import signal
from pathlib import Path

import httpx
import pytest

from services.store import open_store
from tests.services.procs import free_port, spawn, stop, wait_for
from tests.test_cli_evolve import last_json, run

pytestmark = pytest.mark.slow

TINY = """name: tiny
base: quick
set: {population: 30, generations: 4, validation_instances: 5}
factors:
  algorithm: [g1, sgp]
trials: 3
compare: [{factor: algorithm}]
"""
KEYS = ("seed", "status", "success_rate", "median_duration_s", "best_fitness", "tree_size",
        "tree_size_intron_free", "evaluations_to_best", "evaluations")


def _progress(api: str, campaign_id: str) -> dict:
    return httpx.get(f"{api}/api/campaigns/{campaign_id}", timeout=10).json()


def _up(db: Path, endpoint: str, port: int, log: Path):  # type: ignore[no-untyped-def]
    up = spawn("up", "--workers", "0", "--db", str(db), "--zenoh", endpoint, "--port",
               str(port), log=log)
    wait_for(lambda: _serving(port), 120, "the API")
    return up


def _finished_trials(db: Path, campaign_id: str) -> int:
    store = open_store(db)
    try:
        return sum(store.get_run(link.run_id).status == "finished"
                   for link in store.list_campaign_runs(campaign_id))
    finally:
        store.close()


def _serving(port: int) -> bool:
    try:
        return httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=2).status_code == 200
    except httpx.TransportError:
        return False


def test_a_campaign_over_rest_survives_kill_9_and_equals_the_local_run(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # one run at a time, so the crash after the first trial surely leaves trials to do
    monkeypatch.setenv("PLUMEFORGE_CAMPAIGN_CONCURRENCY", "1")
    config = tmp_path / "tiny.yaml"
    config.write_text(TINY)
    db, port, zport = tmp_path / "c.db", free_port(), free_port()
    api, endpoint = f"http://127.0.0.1:{port}", f"tcp/127.0.0.1:{zport}"
    up = _up(db, endpoint, port, tmp_path / "up1")
    workers = [spawn("worker", "--connect", endpoint, "--processes", "1",
                     log=tmp_path / f"worker{k}") for k in range(2)]
    second = None
    try:
        created = last_json(run("campaign", "submit", str(config), "--url", api, "--json"))
        cid = created["campaign_id"]
        assert created["progress"]["total"] == 6
        wait_for(lambda: _progress(api, cid)["progress"]["done"] >= 1, 300, "a first trial")
        stop(up, signal.SIGKILL)  # the coordinator crashes mid-campaign...
        stop(workers[0], signal.SIGKILL)  # ...and so does a worker
        assert _finished_trials(db, cid) < 6  # the crash left trials to do
        second = _up(db, endpoint, port, tmp_path / "up2")
        wait_for(lambda: _progress(api, cid)["status"] == "finished", 600, "the campaign")
        state = _progress(api, cid)
        assert state["progress"]["done"] == 6 and state["progress"]["failed"] == 0
        runs = httpx.get(f"{api}/api/runs", timeout=10).json()
        assert runs["total"] == 6  # every trial evolved once: none lost, none twice
        out = tmp_path / "service"
        proc = run("campaign", "fetch", cid, "--out", str(out), "--url", api)
        assert proc.returncode == 0, proc.stderr
        csv = httpx.get(f"{api}/api/campaigns/{cid}/results.csv", timeout=10)
        assert csv.status_code == 200 and csv.text.count("\n") == 7
        report = httpx.get(f"{api}/api/campaigns/{cid}/report", timeout=60)
        assert report.status_code == 200 and report.text.count("<svg") == 6
    finally:
        for p in [up, second, *workers]:
            if p is not None:
                stop(p)
    served = json.loads((out / "results.json").read_text())
    local = tmp_path / "local"
    last_json(run("campaign", "run", str(config), "--local", "--processes", "1", "--out",
                  str(local), "--json"))
    alone = json.loads((local / "results.json").read_text())
    assert [(r["trial"], r["algorithm"]) for r in served] == [
        (r["trial"], r["algorithm"]) for r in alone]
    assert [{k: r[k] for k in KEYS} for r in served] == [{k: r[k] for k in KEYS} for r in alone]
    assert json.loads((out / "stats.json").read_text()) == json.loads(
        (local / "stats.json").read_text())


def test_campaign_routes_name_what_is_wrong(tmp_path: Path) -> None:
    db, port, zport = tmp_path / "c.db", free_port(), free_port()
    api = f"http://127.0.0.1:{port}"
    up = _up(db, f"tcp/127.0.0.1:{zport}", port, tmp_path / "up")
    try:
        bad = httpx.post(f"{api}/api/campaigns", timeout=30, json={
            "name": "x", "factors": {"algorithm": ["g1", "g9"]}})
        assert bad.status_code == 422 and "algorithm = 'g9'" in bad.text
        big = httpx.post(f"{api}/api/campaigns", timeout=30, json={
            "name": "x", "factors": {"algorithm": ["g1"]},
            "set": {"population": 100_000, "generations": 100_000}})
        assert big.status_code == 422 and "over the limit" in big.text
        assert httpx.get(f"{api}/api/campaigns/nope", timeout=10).status_code == 404
        assert httpx.get(f"{api}/api/campaigns?status=paused", timeout=10).status_code == 422
        assert httpx.get(f"{api}/api/campaigns", timeout=10).json() == []
    finally:
        stop(up)
