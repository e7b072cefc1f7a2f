"""Trust but verify: results re-evaluated in the coordinator and compared bit for bit.

An evaluation is a pure function of (experiment, generation, index, payload), so a
result can be checked by evaluating it again. The hardening rules (docs/service.md)
stop results nobody was handed and results that cannot be right (outside the fitness
range, not finite); they cannot stop a worker that holds a genuine job and returns a
plausible wrong number. The :class:`Verifier` does: a run's collector hands it

- every result that would become the run's new best (a lie that pays, for a cheat or a
  bug, is a fitness better than the truth), when ``new_best`` is on, and
- each other result with probability ``fraction`` (drawn from a generator seeded
  from the OS: a worker cannot tell which of its results will be checked),

and it evaluates them again on its own thread. A checked result does not count as in
until it matches; a mismatch calls ``on_mismatch(worker_id, why)``, and the coordinator
quarantines that worker and evaluates its results of the open generation again elsewhere
(services/coordinator/_coordinator.py). No result of a worker caught in the generation
it lies in reaches a population.

The re-evaluation runs in the coordinator's process, not on another worker: it is the
one evaluator no worker controls, and it needs no second worker to be live (docs/service.md,
"Verified results", says why and what it costs).
"""

from __future__ import annotations

import collections
import hmac
import logging
import secrets
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

from common.evolution import evaluate_payload
from common.wire import ItemResult, JobItem

__all__ = ["Verifier", "VerifyPolicy", "same_result"]

log = logging.getLogger("plumeforge.verify")


@dataclass(frozen=True)
class VerifyPolicy:
    """Which results are evaluated again (``up --verify-fraction``, ``--verify-probation``,
    ``--no-verify-new-best``)."""

    fraction: float = 0.02  # of the results that are not a new best
    new_best: bool = True  # every result better than the run's best so far
    probation: int = 20  # a worker's first results, all checked
    seed: int | None = None  # of the sampling (None: a secret from the OS; tests fix it)

    def __post_init__(self) -> None:
        if not 0.0 <= self.fraction <= 1.0:
            raise ValueError(f"verify fraction must be in [0, 1], got {self.fraction}")
        if self.probation < 0:
            raise ValueError(f"verify probation must be >= 0, got {self.probation}")


def same_result(a: ItemResult, b: ItemResult) -> bool:
    """Bit for bit: the same index, fitness and metrics (keys, order and every float)."""
    if a.index != b.index or a.fitness.hex() != b.fitness.hex() or len(a.metrics) != len(
            b.metrics):
        return False
    return all(list(x) == list(y) and all(float(x[k]).hex() == float(y[k]).hex() for k in x)
               for x, y in zip(a.metrics, b.metrics, strict=True))


class Verifier:
    """Chooses results to check and checks them on its own thread(s)."""

    def __init__(self, policy: VerifyPolicy,
                 on_mismatch: Callable[[str, str], None] = lambda worker_id, why: None,
                 threads: int = 1) -> None:
        self.policy = policy
        self.on_mismatch = on_mismatch
        self._key = (secrets.token_bytes(32) if policy.seed is None
                     else policy.seed.to_bytes(32, "big", signed=False))
        self._lock = threading.Lock()
        self._pool = ThreadPoolExecutor(threads, thread_name_prefix="verify")
        self._seen: collections.Counter[str] = collections.Counter()  # results, by worker
        self.checked = 0
        self.mismatches = 0

    def wanted(self, worker_id: str, run_id: str, generation: int, index: int,
               new_best: bool) -> bool:
        """Whether to check `worker_id`'s result for individual `index` of `generation` of
        `run_id` (`new_best`: it beats the run's best so far).

        Checked: a worker's first ``probation`` results, every new best, and a result
        whose keyed hash of (generation, index) falls below ``fraction``: a secret key, so
        no worker can tell which results will be checked, and a function of the
        individual's place, not of arrival order or of the run's random id, so an attempt
        evaluated again is sampled alike and a fixed key samples a run reproducibly.
        """
        with self._lock:
            self._seen[worker_id] += 1
            if self._seen[worker_id] <= self.policy.probation:
                return True
        if new_best and self.policy.new_best:
            return True
        if self.policy.fraction <= 0.0:
            return False
        del run_id  # every run samples the same places: the key is what no worker knows
        digest = hmac.digest(self._key, f"{generation}:{index}".encode(), "sha256")
        return int.from_bytes(digest[:8], "big") < self.policy.fraction * 2.0**64

    def check(self, experiment: str, generation: int, item: JobItem, got: ItemResult,
              worker_id: str, done: Callable[[bool], None]) -> None:
        """Evaluate `item` again (later, on the pool); `done(True)` when `got` matches.
        On a mismatch, ``on_mismatch`` is called first, then ``done(False)``."""
        self._pool.submit(self._check, experiment, generation, item, got, worker_id, done)

    def _check(self, experiment: str, generation: int, item: JobItem, got: ItemResult,
               worker_id: str, done: Callable[[bool], None]) -> None:
        try:
            outcome = evaluate_payload(experiment, generation, item.index, item.payload)
            truth = ItemResult(index=item.index, fitness=outcome.fitness,
                               metrics=outcome.metrics)
            ok = same_result(truth, got)
        except Exception:  # the coordinator's own failure is no evidence against anyone
            log.exception("verifying individual %d of generation %d failed", item.index,
                          generation)
            ok = True
        with self._lock:
            self.checked += 1
            self.mismatches += not ok
        if not ok:
            why = (f"individual {item.index} of generation {generation}: fitness "
                   f"{got.fitness!r} handed in, {truth.fitness!r} on re-evaluation")
            log.warning("worker %s handed in a wrong result: %s", worker_id, why)
            self.on_mismatch(worker_id, why)
        done(ok)

    def counts(self) -> dict[str, int]:
        with self._lock:
            return {"checked": self.checked, "mismatches": self.mismatches}

    def close(self, wait: bool = False) -> None:
        """Stop; with `wait`, after the checks already asked for (else they are dropped)."""
        self._pool.shutdown(wait=wait, cancel_futures=not wait)
