"""CPU per individual of one evaluation: `python bench/eval_cpu.py [experiment] [passes]`.

Evaluates the ~500 individuals of generation 2 of an experiment (default
g1_stable_corner; generations 0 and 1 told random fitness, so the trees are
those a run evolves early) in this process, `passes` times (default 3), and
prints the best pass's CPU time per individual in ms. CPU time, not wall
clock: this VM is shared. To compare two commits, run it alternately in a
checkout of each (``PYTHONPATH=<checkout>``) and compare the medians. For
the split between the numba kernel and the Python around it, in pool
processes and service workers, see bench/service_eval_split.py.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from common.config import load_experiment
from common.evolution import evaluate_payload, method_of


def main(experiment: str = "g1_stable_corner", passes: int = 3) -> None:
    exp = load_experiment(experiment)
    engine = method_of(exp)
    state = engine.init()
    rng = np.random.default_rng(0)
    for _ in range(2):
        state = engine.tell(state, rng.random(len(engine.ask(state))))
    payloads = engine.ask(state)
    exp_json = exp.model_dump_json()
    for i, p in enumerate(payloads[:50]):  # kernels and the instance loaded
        evaluate_payload(exp_json, 2, i, p)
    best = float("inf")
    for _ in range(passes):
        t = time.process_time()
        for i, p in enumerate(payloads):
            evaluate_payload(exp_json, 2, i, p)
        best = min(best, (time.process_time() - t) / len(payloads) * 1e3)
    print(f"{experiment}: {best:.3f} ms CPU per individual (best of {passes} passes over "
          f"{len(payloads)})")


if __name__ == "__main__":
    main(*(sys.argv[1:2] or []), *(int(a) for a in sys.argv[2:3]))
