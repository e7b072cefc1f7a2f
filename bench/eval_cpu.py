"""CPU per individual of one evaluation: `python bench/eval_cpu.py [experiment] [passes]`.

Evaluates the 500 individuals of generation 2 of an experiment (default
g1_stable_corner; generations 0 and 1 told random fitness, so the trees are
those a run evolves early) in this process, `passes` times (default 3), and
prints the best pass's CPU time per individual in ms, then the split between
the numba episode kernel and the Python around it. CPU time, not wall clock:
this VM is shared. To compare two commits, run it alternately in a checkout
of each (``PYTHONPATH=<checkout>``) and compare the medians.
"""

from __future__ import annotations

import sys
import time

import numpy as np

import common.controllers._episode as episode
from common.config import load_experiment
from common.evolution import RunEngine, evaluate_payload


def main(experiment: str = "g1_stable_corner", passes: int = 3) -> None:
    exp = load_experiment(experiment)
    engine = RunEngine(exp)
    state = engine.init()
    rng = np.random.default_rng(0)
    for _ in range(2):
        state = engine.tell(state, rng.random(len(engine.ask(state))))
    payloads = engine.ask(state)
    exp_json = exp.model_dump_json()
    for i, p in enumerate(payloads[:50]):  # kernels and the instance loaded
        evaluate_payload(exp_json, 2, i, p)
    kernel = episode._episode_arrays
    in_kernel = [0.0]

    def timed(*args: object) -> object:
        t = time.process_time()
        try:
            return kernel(*args)
        finally:
            in_kernel[0] += time.process_time() - t

    def best_pass() -> tuple[float, float]:
        """(CPU ms per individual, of which in the kernel) of the fastest pass."""
        runs = []
        for _ in range(passes):
            in_kernel[0] = 0.0
            t = time.process_time()
            for i, p in enumerate(payloads):
                evaluate_payload(exp_json, 2, i, p)
            runs.append(((time.process_time() - t) / len(payloads) * 1e3,
                         in_kernel[0] / len(payloads) * 1e3))
        return min(runs)

    best_total, _ = best_pass()  # unpatched: the figure to compare
    setattr(episode, "_episode_arrays", timed)  # noqa: B010 (a diagnostic's patch)
    try:
        split_total, best_kernel = best_pass()  # patched: the split
    finally:
        setattr(episode, "_episode_arrays", kernel)  # noqa: B010
    best_python = split_total - best_kernel
    print(f"{experiment}: {best_total:.3f} ms CPU per individual (best of {passes} passes "
          f"over {len(payloads)}); kernel {best_kernel:.3f} ms, Python around it "
          f"{best_python:.3f} ms")


if __name__ == "__main__":
    main(*(sys.argv[1:2] or []), *(int(a) for a in sys.argv[2:3]))
