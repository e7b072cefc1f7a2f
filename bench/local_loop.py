"""`evolve --local` before and after it ran the service's run loop: wall seconds.

A: the plain loop it used to run (a spawn pool of P processes evaluating
4·P chunks per generation, then one validation of the best).
B: what it runs now (plumeforge.local: the coordinator's run loop on the
in-process transport, P worker threads handing their jobs to a spawn pool of
P processes; the per-generation replay of the best, the commits to a memory
store and the final validation with trajectories all included).
Both sides start their pool inside the timed region, as the command does.
Rounds alternate A and B; prints each side's median and B/A.

    python bench/local_loop.py [experiment=quick] [processes=2] [rounds=3]
"""

from __future__ import annotations

import statistics
import sys
import time

from common.config import load_experiment
from common.controllers import validate
from common.evolution import LocalEvaluator, evolve, method_of, population_sha256
from plumeforge.local import local_coordinator


def plain(name: str, processes: int) -> tuple[float, str]:
    exp = load_experiment(name)
    t0 = time.perf_counter()
    with LocalEvaluator(exp, processes) as evaluator:
        result = evolve(exp, evaluator)
    method = result.engine
    validate(method.controller(result.best), method.scenario, exp.validation_instances)
    return time.perf_counter() - t0, population_sha256(method, result.state)


def run_loop(name: str, processes: int) -> tuple[float, str]:
    exp = load_experiment(name)
    t0 = time.perf_counter()
    with local_coordinator(workers=processes, processes=processes) as coordinator:
        run = coordinator.wait(coordinator.submit(exp))
        seconds = time.perf_counter() - t0
    method = method_of(exp)
    return seconds, population_sha256(method, method.loads(run.engine_state or b""))


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "quick"
    processes = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 3
    a, b = [], []
    for _ in range(rounds):
        (sa, ha), (sb, hb) = plain(name, processes), run_loop(name, processes)
        assert ha == hb, "the two loops disagree"
        a.append(sa)
        b.append(sb)
        print(f"plain {sa:6.2f} s   run loop {sb:6.2f} s", flush=True)
    ma, mb = statistics.median(a), statistics.median(b)
    print(f"{name}, {processes} processes, {rounds} rounds: plain loop {ma:.2f} s, "
          f"run loop {mb:.2f} s, B/A {mb / ma:.2f} (same population hash)")


if __name__ == "__main__":
    main()
