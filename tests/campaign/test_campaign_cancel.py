"""A campaign cancelled at once, while its thread is submitting its runs: every run it
submitted ends cancelled, and a coordinator restarted on the same store resumes none.

The real coordinator and campaign manager on a real SQLite file; no worker, so no run
can end by itself and a run still `queued` or `running` is one the cancel missed. The
cancel comes right after the submit returns, or from another thread after a delay that
walks through the submission loop's first milliseconds.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

from common.campaign import parse_campaign
from plumeforge.local import local_coordinator
from services.campaigns import CampaignManager
from services.store import open_store

FOUR = {"name": "four", "base": "quick",
        "set": {"population": 10, "generations": 3, "validation_instances": 2},
        "factors": {"algorithm": ["g1", "sgp"]}, "trials": 2,
        "compare": [{"factor": "algorithm"}]}
ROUNDS = 20


def test_a_campaign_cancelled_at_once_cancels_every_run_it_submitted(tmp_path: Path) -> None:
    config = parse_campaign(FOUR)
    db = tmp_path / "c.db"
    campaign_ids = []
    with local_coordinator(open_store(db)) as coordinator:
        manager = CampaignManager(coordinator, concurrency=4)
        for k in range(ROUNDS):
            campaign_id = manager.submit(config).campaign_id
            campaign_ids.append(campaign_id)
            if k % 2 == 0:  # at once, on the thread that submitted it
                manager.cancel(campaign_id)
            else:  # from another thread, racing the submission loop
                delay = (k // 2) * 0.005  # 0 to 45 ms
                racer = threading.Thread(target=lambda c=campaign_id, d=delay: (
                    time.sleep(d), manager.cancel(c)))
                racer.start()
                racer.join()
        end = time.monotonic() + 60
        while manager.busy():
            assert time.monotonic() < end, "a campaign thread goes on after its cancel"
            time.sleep(0.05)
        time.sleep(0.5)  # a submission the cancel missed would be made by now
        store = coordinator.store
        links = {c: store.list_campaign_runs(c) for c in campaign_ids}
        statuses = {r.run_id: r.status for r in store.list_runs()}
        assert {store.get_campaign(c).status for c in campaign_ids} == {"cancelled"}
        linked = [link.run_id for c in campaign_ids for link in links[c]]
        assert sorted(linked) == sorted(statuses)  # every run is a campaign's, linked once
        assert sum(len(links[c]) for c in campaign_ids) > 0  # some were submitted at all
        left = {run_id: s for run_id, s in statuses.items() if s != "cancelled"}
        assert left == {}, f"{len(left)} of {len(statuses)} runs not cancelled: {left}"
        manager.close()
    with local_coordinator(open_store(db)) as again:
        assert again.start() == []  # nothing to resume
        assert CampaignManager(again).start() == []
        assert {r.status for r in again.store.list_runs()} == {"cancelled"}
