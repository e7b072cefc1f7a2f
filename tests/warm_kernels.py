"""Compile the numba kernels the test suite runs into the on-disk cache, once, first.

Run by tests/conftest.py before any test (on pytest's main process, before
the xdist workers start): on a fresh checkout the cache is empty, and without
this every process a test starts (`up`, its workers, the xdist workers
themselves) compiled the same kernels at the same time, about 45 s of CPU
each. ``python -m tests.warm_kernels`` prints what it warmed and how long it
took; PLUMEFORGE_WARM=0 skips it.
"""

from __future__ import annotations

import time

import numpy as np

from common.config import ExperimentConfig, load_environment, load_experiment
from common.controllers import run_episode
from common.evolution import method_of
from common.sim import cached_instance, episode_start, plume_maps

# one of each kind of run: trees (GSynGP and SGP, one robot and a team, with Infotaxis()),
# the two GAs: label -> (bundled experiment, overrides)
RUNS: dict[str, tuple[str, dict[str, object]]] = {
    "quick": ("quick", {}), "quick_team": ("quick", {"robots": 3, "primitives": "osl_team"}),
    "sgp": ("quick", {"algorithm": "sgp"}), "gpi_short": ("gpi_short", {}),
    "ei_short": ("ei_short", {}), "idb_short": ("idb_short", {})}


def warm_run(name: str, overrides: dict[str, object]) -> None:
    base = load_experiment(name)
    exp = ExperimentConfig.model_validate({**base.model_dump(), "population": 10,
                                           "evaluations": 1, **overrides})
    method = method_of(exp)
    state = method.init()
    payloads = method.ask(state)
    fitness = np.array([method.evaluate(p, 0, i).fitness for i, p in enumerate(payloads)])
    state = method.tell(state, fitness)
    method.ask(state)  # the variation operators
    scenario = method.scenario
    instance = cached_instance(scenario.environment, 0)
    poses, seed = episode_start(scenario.environment, scenario.start, 0, scenario.robots,
                                (exp.seed, 0, 0, 0), instance.world)
    run_episode(method.controller(payloads[0]), instance, poses, seed, record=True)


def main() -> None:
    t0 = time.perf_counter()
    for label, (name, overrides) in RUNS.items():
        t = time.perf_counter()
        warm_run(name, overrides)
        print(f"  {label}: {time.perf_counter() - t:.1f} s", flush=True)
    inst = cached_instance(load_environment("stable"), 0)
    plume_maps(inst.tape, inst.world)
    print(f"numba kernels warm in {time.perf_counter() - t0:.1f} s", flush=True)


if __name__ == "__main__":
    main()
