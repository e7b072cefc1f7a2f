"""The evaluation cache: a run evaluates each distinct controller once.

With per-trial start poses (the experiment's `start_poses`), an evaluation is
a pure function of the controller and the run's instance and seeds: the same
controller scores the same fitness and metrics in every generation. The key
is the method's (`Method.cache_key`, set by the experiment's
`evaluation_cache`): the genome, or the tree after intron removal
(common.gp.simplify never changes behaviour), so that two trees differing only
in code that never runs share one evaluation. An individual without a key
(None: poses per evaluation, or the cache off) is always evaluated.

The cache is an optimisation only: a resumed run starts with an empty one and
evaluates again what it would have found there, with the same numbers.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

__all__ = ["CachePlan", "EvaluationCache"]

T = TypeVar("T")
Payload = dict[str, Any]


@dataclass(frozen=True)
class CachePlan(Generic[T]):
    """One generation: which individuals to evaluate, and how to fill in the others."""

    keys: list[str | None]
    evaluate: list[int]  # indices to evaluate: the first of each key not known yet
    hits: int  # individuals served without an evaluation of their own
    _cache: EvaluationCache[T]

    def complete(self, outcomes: Mapping[int, T]) -> dict[int, T]:
        """Every individual's outcome, from `outcomes` of the indices in `evaluate`."""
        known = self._cache.known
        for index in self.evaluate:
            key = self.keys[index]
            if key is not None:
                known[key] = outcomes[index]
        return {i: outcomes[i] if key is None or i in outcomes else known[key]
                for i, key in enumerate(self.keys)}


class EvaluationCache(Generic[T]):
    """Outcomes by key, for one run; `key(payload)` is None for an individual to evaluate
    whatever it is (Method.cache_key)."""

    def __init__(self, key: Callable[[Payload], str | None]) -> None:
        self.key = key
        self.known: dict[str, T] = {}

    def plan(self, payloads: Sequence[Payload]) -> CachePlan[T]:
        keys = [self.key(p) for p in payloads]
        evaluate, first = [], set()
        for i, key in enumerate(keys):
            if key is None:
                evaluate.append(i)
            elif key not in self.known and key not in first:
                first.add(key)
                evaluate.append(i)
        return CachePlan(keys, evaluate, len(keys) - len(evaluate), self)
