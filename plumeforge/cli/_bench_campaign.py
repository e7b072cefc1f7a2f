"""`plumeforge bench campaign`: a chapter-4 cell on the service, timed, and how busy the
worker pool stays.

One cell (one scenario, `trials` trials of GSynGP G1 with F2 × 3 evaluations; thesis
scale: 30 trials, population 500, 100 generations), each trial validated as its run
ends. It runs on the stack `up` builds: a coordinator on a SQLite file, Zenoh over
loopback TCP, `workers` local worker processes, and the campaign manager with its
bounded concurrency.
- `cell_minutes`: from the campaign's submission to its last trial's validation.
- `pool_busy_fraction`: the mean, over samples every 0.25 s while the campaign runs,
  of min(jobs in flight, worker processes) / worker processes. A worker holds one job at
  a time and evaluates while it holds it, so this is the share of the pool at work. What
  it misses: the time a worker spends receiving a job and sending its result.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

from common.campaign import parse_campaign

__all__ = ["bench_campaign"]


def bench_campaign(trials: int, population: int, generations: int, workers: int,
                   environment: str, start: str, concurrency: int) -> dict[str, Any]:
    from plumeforge.cli._bench_service import service_stack
    from services.campaigns import CampaignManager

    config = parse_campaign({
        "name": "bench", "base": "g1_stable_corner",
        "set": {"population": population, "generations": generations, "fitness": "F2",
                "evaluations": 3, "environment": environment, "start": start},
        "factors": {"algorithm": ["g1"]}, "trials": trials})
    with service_stack(workers) as coordinator:
        manager = CampaignManager(coordinator, concurrency)
        t0 = time.perf_counter()
        campaign_id = manager.submit(config).campaign_id
        samples = []
        while manager.busy():
            in_flight = coordinator.dispatcher.snapshot()["in_flight"]
            samples.append(min(in_flight, workers) / workers)
            time.sleep(0.25)
        seconds = time.perf_counter() - t0
        rows = manager.rows(campaign_id)
        manager.close()
    finished = [r for r in rows if r["status"] == "finished"]
    evaluations = sum(r["evaluations"] for r in rows)
    return {"cell_minutes": round(seconds / 60, 2),
            "pool_busy_fraction": round(statistics.fmean(samples), 4) if samples else None,
            "trials": trials, "finished": len(finished), "population": population,
            "generations": generations, "workers": workers, "concurrency": concurrency,
            "scenario": f"{environment}/{start}", "evaluations": evaluations,
            "evaluations_per_s": round(evaluations / seconds, 1),
            "median_success_rate": statistics.median(r["success_rate"] for r in finished)
            if finished else None}
