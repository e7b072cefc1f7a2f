"""Scale-out over a real link: a worker in another network namespace joins over TCP.

As root, the `link` fixture (tests/deploy/netns.py) makes a network
namespace and a veth pair with unique names and puts two addresses of a
private /30 on the two ends (nothing else on the host is touched); the test
starts `plumeforge up --workers 0` listening on the host end only, and
`plumeforge worker` inside the namespace, whose only way out is the veth.
The run must finish, and every job must have been evaluated by that worker.
Namespace and veth are deleted in teardown.
"""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest
import yaml

from tests.deploy.netns import Link
from tests.services.procs import PLUMEFORGE, free_port, stop

pytestmark = pytest.mark.slow

TINY = {"name": "netns", "algorithm": "g1", "environment": "stable", "start": "corner",
        "robots": 1, "fitness": "F2", "evaluations": 1, "population": 20, "generations": 3,
        "seed": 5, "validation_instances": 3}
RUN_TIMEOUT_S = 400  # generous: a cold numba cache compiles for about a minute


def test_worker_in_another_netns_evaluates_the_run(link: Link, tmp_path: Path) -> None:
    from services.store import open_store

    experiment = tmp_path / "netns.yaml"
    experiment.write_text(yaml.safe_dump(TINY))
    db = tmp_path / "x.db"
    endpoint = f"tcp/{link.host_ip}:{free_port(link.host_ip)}"
    cli = PLUMEFORGE
    worker_log = tmp_path / "worker.err"
    with open(tmp_path / "up.out", "wb") as up_out, open(tmp_path / "up.err", "wb") as up_err, \
            open(worker_log, "wb") as worker_err:
        up = subprocess.Popen([*cli, "up", "--workers", "0", "--zenoh", endpoint, "--db", str(db),
                               "--submit", str(experiment), "--exit-when-done", "--json"],
                              stdout=up_out, stderr=up_err)
        worker = subprocess.Popen(["ip", "netns", "exec", link.netns, *cli, "worker",
                                   "--connect", endpoint, "--processes", "1"],
                                  stdout=subprocess.DEVNULL, stderr=worker_err)
        try:
            up.wait(RUN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            pass
        finally:
            stop(up)
            stop(worker)
    up_log = (tmp_path / "up.err").read_text()[-3000:]
    assert up.returncode == 0, up_log + worker_log.read_text()[-3000:]

    (summary,) = [json.loads(line) for line in (tmp_path / "up.out").read_text().splitlines()
                  if line.startswith("{")]
    assert summary["status"] == "finished"
    assert summary["generations"] == 3
    assert len(summary["best_fitness"]) == 3

    # The worker the coordinator saw is the one in the namespace: its id is in the
    # namespace worker's own log, it is the only worker ever known, and it did every job.
    ns_ids = set(re.findall(r"worker (\S+) connected to ", worker_log.read_text()))
    assert len(ns_ids) == 1, worker_log.read_text()[-3000:]
    store = open_store(db)
    try:
        assert {w.worker_id for w in store.list_workers()} == ns_ids
        jobs = store.list_jobs(summary["run_id"])
    finally:
        store.close()
    assert jobs and {j.state for j in jobs} == {"done"}
    assert {j.worker_id for j in jobs} == ns_ids
    assert {j.generation for j in jobs} == {0, 1, 2}
