"""Workers that hold genuine jobs and hand in wrong results, as worker processes on the
real Zenoh path: ``python -m tests.services.wrong_workers KIND ENDPOINT``.

- ``dishonest``: every fitness at half its value, a better one (a lie that pays);
- ``garbage``: a buggy worker: fitness and metrics drawn at random inside the fitness
  range, so the hardening's range check passes them.
"""

from __future__ import annotations

import random
import sys

from common.config import ExperimentConfig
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


KINDS: dict[str, type[Worker]] = {"dishonest": DishonestWorker, "garbage": GarbageWorker}

if __name__ == "__main__":
    kind, endpoint = sys.argv[1], sys.argv[2]
    worker_main(endpoint, worker=KINDS[kind], log_level="INFO")
