"""The campaign manager in this process (local coordinator and workers, a SQLite store):
one event per finished trial, the rows of the local runner, and a restart that neither
loses a trial nor evolves one twice."""

from __future__ import annotations

import queue
import time
from pathlib import Path

from common.campaign import parse_campaign
from common.config import ExperimentConfig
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


def test_a_transfer_cell_validates_the_source_best_on_more_robots(tmp_path: Path) -> None:
    from common.controllers import validate
    from common.evolution import method_of

    config = parse_campaign({**TINY, "factors": {"algorithm": ["g1"]}, "compare": [],
                             "transfers": {"algorithm": {"g1to3": {
                                 "from": "g1", "set": {"robots": 3}}}}})
    with local_coordinator(open_store(tmp_path / "t.db"), workers=1) as coordinator:
        local = run_campaign(coordinator, config)
        manager = CampaignManager(coordinator)
        cid = manager.submit(config).campaign_id
        _wait(manager)
        served = manager.rows(cid)
        run = coordinator.store.get_run(local[0]["run_id"])
    assert [(r["trial"], r["algorithm"]) for r in local] == [
        (0, "g1"), (0, "g1to3"), (1, "g1"), (1, "g1to3")]
    assert [{k: r[k] for k in KEYS[1:]} for r in served] == [
        {k: r[k] for k in KEYS[1:]} for r in local]
    transfer = local[1]
    assert transfer["run_id"] == local[0]["run_id"] and transfer["evaluations"] == 0
    assert transfer["best_fitness"] is None and transfer["tree_size"] == local[0]["tree_size"]
    # the same as validating trial 0's best on three robots by hand
    source = method_of(ExperimentConfig.model_validate(run.experiment))
    best, _ = source.best(source.loads(run.engine_state))
    team = method_of(config.cells()[1].trial(config, 0))
    expected = validate(team.controller(best), team.scenario, 4).summary()["success_rate"]
    assert transfer["success_rate"] == expected
