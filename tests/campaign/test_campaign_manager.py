"""The campaign manager in this process (local coordinator and workers, a SQLite store):
one event per finished trial, the rows of the local runner, and a restart that neither
loses a trial nor evolves one twice."""

from __future__ import annotations

import queue
import time
from pathlib import Path

from common.campaign import parse_campaign
from plumeforge.local import local_coordinator
from services.campaigns import CampaignManager, run_campaign
from services.store import open_store

TINY = {"name": "tiny", "base": "quick",
        "set": {"population": 30, "generations": 4, "validation_instances": 4},
        "factors": {"algorithm": ["g1", "sgp"]}, "trials": 2,
        "compare": [{"factor": "algorithm"}]}
KEYS = ("trial", "algorithm", "seed", "status", "success_rate", "best_fitness", "tree_size",
        "evaluations_to_best")


def _wait(manager: CampaignManager, timeout: float = 300) -> None:
    end = time.monotonic() + timeout
    while manager.busy():
        assert time.monotonic() < end, "the campaign did not finish"
        time.sleep(0.1)


def test_trials_are_announced_and_rows_equal_the_local_runner(tmp_path: Path) -> None:
    config = parse_campaign(TINY)
    with local_coordinator(open_store(tmp_path / "a.db"), workers=1) as coordinator:
        events = coordinator.subscribe()
        manager = CampaignManager(coordinator, concurrency=3)
        record = manager.submit(config)
        _wait(manager)
        rows = manager.rows(record.campaign_id)
        assert coordinator.store.get_campaign(record.campaign_id).status == "finished"
    seen = []
    while True:
        try:
            seen.append(events.get_nowait())
        except queue.Empty:
            break
    trials = [d for k, d in seen if k == "campaign_trial"]
    assert len(trials) == 4 and {d["campaign_id"] for d in trials} == {record.campaign_id}
    assert sorted((d["row"]["trial"], d["row"]["algorithm"]) for d in trials) == [
        (0, "g1"), (0, "sgp"), (1, "g1"), (1, "sgp")]
    assert ("campaign_status", {"campaign_id": record.campaign_id, "status": "finished"}) in seen
    with local_coordinator(workers=1) as coordinator:
        local = run_campaign(coordinator, config)
    assert [{k: r[k] for k in KEYS} for r in rows] == [{k: r[k] for k in KEYS} for r in local]


def test_a_restarted_coordinator_finishes_the_campaign_once(tmp_path: Path) -> None:
    config = parse_campaign({**TINY, "trials": 3})
    db = tmp_path / "b.db"
    with local_coordinator(open_store(db), workers=1) as coordinator:
        manager = CampaignManager(coordinator, concurrency=2)
        cid = manager.submit(config).campaign_id
        while len(coordinator.store.list_campaign_runs(cid)) < 3:
            time.sleep(0.05)
        manager.close()  # stopped mid-way: the campaign stays "running"
    store = open_store(db)
    assert store.get_campaign(cid).status == "running"
    store.close()
    with local_coordinator(open_store(db), workers=1) as coordinator:
        coordinator.start()  # resumes the runs
        manager = CampaignManager(coordinator, concurrency=2)
        assert manager.start() == [cid]
        _wait(manager)
        store = coordinator.store
        links = store.list_campaign_runs(cid)
        assert [(link.trial, link.cell) for link in links] == [
            (t, c) for t in range(3) for c in range(2)]
        assert len(store.list_runs()) == 6 and store.get_campaign(cid).status == "finished"
        assert all(store.get_run(link.run_id).status == "finished" for link in links)
        assert manager.progress(cid)["done"] == 6
