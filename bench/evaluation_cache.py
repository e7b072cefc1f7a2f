"""The evaluation cache's worth: a local run under each `evaluation_cache`, wall seconds.

    python bench/evaluation_cache.py [experiment=quick] [processes=2] [rounds=2]

Prints, for `evaluation_cache` off, genome and intron_free, the median wall
time of `rounds` runs of the plain local loop (common.evolution.evolve with a
LocalEvaluator pool), the individuals the cache answered, and the seconds the
coordinator side spent keying the individuals (`Method.cache_key`: hashing,
and intron removal for intron_free) in one run. All give the same population
(tests/evolution/test_cache.py).
"""

from __future__ import annotations

import statistics
import sys
import time

from common.config import load_experiment
from common.evolution import LocalEvaluator, Method, evolve


def _run(name: str, mode: str, processes: int) -> tuple[float, int]:
    exp = load_experiment(name).model_copy(update={"evaluation_cache": mode})
    with LocalEvaluator(exp, processes) as evaluator:
        t0 = time.perf_counter()
        result = evolve(exp, evaluator)
        return time.perf_counter() - t0, sum(s.cache_hits for s in result.history)


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "quick"
    processes = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 2
    keyed = Method.cache_key
    spent = [0.0]

    def timed(self: Method, payload: dict) -> str | None:  # type: ignore[type-arg]
        t0 = time.perf_counter()
        try:
            return keyed(self, payload)
        finally:
            spent[0] += time.perf_counter() - t0

    Method.cache_key = timed  # type: ignore[method-assign]
    print(f"{name}, {processes} processes, median of {rounds} runs each")
    for mode in ("off", "genome", "intron_free"):
        spent[0] = 0.0
        runs = [_run(name, mode, processes) for _ in range(rounds)]
        print(f"  evaluation_cache {mode:11s} {statistics.median(t for t, _ in runs):6.2f} s, "
              f"{runs[0][1]:5d} individuals answered by the cache, "
              f"{spent[0] / rounds:.2f} s keying per run")


if __name__ == "__main__":
    main()
