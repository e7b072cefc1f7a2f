"""Workers that hold genuine jobs and hand in wrong results, as worker processes on the
real Zenoh path: ``python -m tests.services.wrong_workers KIND ENDPOINT``.

- ``dishonest``: every fitness at half its value, a better one (a lie that pays);
- ``garbage``: a buggy worker: fitness and metrics drawn at random inside the fitness
  range, so the hardening's range check passes them;
- ``patient``: a careful liar: from generation 1 on (past its probation), on 1 % of its
  results and only on bad ones (never a new best), a fitness 3 % better with its
  metrics changed to match, so that the result agrees with itself; only the sample can
  catch it, generations after its first lie reached a population.
"""

from __future__ import annotations

import hashlib
import random
import sys

import numpy as np

from common.config import ExperimentConfig
from common.controllers import fitness_of_terms
from common.evolution import method_of
from common.wire import ItemResult, JobItem, JobMessage
from workers import Worker, worker_main


class DishonestWorker(Worker):
    def evaluate_item(self, job: JobMessage, item: JobItem) -> ItemResult:
        honest = super().evaluate_item(job, item)
        return honest.model_copy(update={"fitness": honest.fitness * 0.5})


class GarbageWorker(Worker):
    def evaluate_item(self, job: JobMessage, item: JobItem) -> ItemResult:
        low, high = method_of(ExperimentConfig.model_validate_json(job.experiment)).fitness_range()
        rng = random.Random()
        return ItemResult(index=item.index, fitness=rng.uniform(max(low, 0.0), high),
                          metrics=[{"fitness": rng.random(), "success": 0.0}])


def consistent_lie(honest: ItemResult, better: float = 0.03) -> ItemResult:
    """`honest` made `better` (a share) better with its metrics changed to match: d/D of
    each evaluation lowered, and every fitness recomputed from the terms as an honest
    worker computes it, so the result agrees with itself (Method.outcome_error)."""
    rows = []
    for row in honest.metrics:
        lied = {**row, "d_over_D": max(0.0, row["d_over_D"] - better * row["fitness"])}
        lied["fitness"] = fitness_of_terms(lied, "F2")
        rows.append(lied)
    return ItemResult(index=honest.index, fitness=float(np.mean([r["fitness"] for r in rows])),
                      metrics=rows)


def lies_on(generation: int, index: int, share: float) -> bool:
    """The individuals a liar lies on: a share of them, by a hash of its choosing."""
    digest = hashlib.sha256(f"lie:{generation}:{index}".encode()).digest()
    return int.from_bytes(digest[:8], "big") < share * 2.0**64


class PatientLiar(Worker):
    share = 0.01  # of its results, past generation 0 and worse than `bad`
    bad = 1.2  # F2: far from any run's best

    def lies(self, job: JobMessage, item: JobItem, honest: ItemResult) -> bool:
        return (job.generation >= 1 and honest.fitness >= self.bad
                and lies_on(job.generation, item.index, self.share))

    def evaluate_item(self, job: JobMessage, item: JobItem) -> ItemResult:
        honest = super().evaluate_item(job, item)
        return consistent_lie(honest) if self.lies(job, item, honest) else honest


KINDS: dict[str, type[Worker]] = {"dishonest": DishonestWorker, "garbage": GarbageWorker,
                                  "patient": PatientLiar}

if __name__ == "__main__":
    kind, endpoint = sys.argv[1], sys.argv[2]
    worker_main(endpoint, worker=KINDS[kind], log_level="INFO")
