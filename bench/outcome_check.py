"""What the per-result check costs the coordinator: `Method.outcome_error` on honest
results of a tree experiment (docs/service.md, "Verified results").

    python bench/outcome_check.py [EXPERIMENT] [N]

Prints µs per checked result (median of 5 rounds of N checks).
"""

from __future__ import annotations

import statistics
import sys
import time

from common.config import load_experiment
from common.evolution import method_of


def main(experiment: str = "quick", n: int = 5000) -> None:
    method = method_of(load_experiment(experiment))
    payloads = method.ask(method.init())[:20]
    outcomes = [method.evaluate(p, 0, i) for i, p in enumerate(payloads)]
    rounds = []
    for _ in range(5):
        t0 = time.perf_counter()
        for k in range(n):
            o = outcomes[k % len(outcomes)]
            assert method.outcome_error(o.fitness, o.metrics) == ""
        rounds.append((time.perf_counter() - t0) / n * 1e6)
    print(f"experiment {experiment}: {method.exp.evaluations} evaluations per result, "
          f"outcome_error {statistics.median(rounds):.1f} us per result")


if __name__ == "__main__":
    main(*sys.argv[1:2], *(int(a) for a in sys.argv[2:3]))
