"""Compile the numba kernels the test suite runs into the on-disk cache, once, first.

Run by tests/conftest.py before any test (on pytest's main process, before
the xdist workers start): on a fresh checkout the cache is empty, and without
this every process a test starts (`up`, its workers, the xdist workers
themselves) compiled the same kernels at the same time, about 45 s of CPU
each. ``python -m tests.warm_kernels`` prints what it warmed and how long it
took; PLUMEFORGE_WARM=0 skips it.

Two groups, which `make test` warms in two processes at once (one core each): the
episode kernels (`runs`: almost all of it is the one tree-episode kernel, about
a minute), and the functions tests call on their own (`rest`: the GP benchmarks,
Infotaxis's map, the scripted surge-cast, the simulator's functions the reference
interpreter calls one by one), which every xdist worker compiled again before.
"""

from __future__ import annotations

import sys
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


def warm_rest() -> None:
    """What tests call outside an episode kernel (each compiles on its first call)."""
    from common.gp import osl_primitives, random_tree
    from common.gp.benchmarks import run_trial
    from common.infotaxis import PlumeModel, synthetic_searches
    from common.sim import start_poses, surge_cast_episode
    from tests.controllers.reference_interpreter import ReferenceEpisode

    config = load_environment("stable")
    inst = cached_instance(config, 0)
    plume_maps(inst.tape, inst.world)
    for problem in ("santa_fe", "koza1"):
        run_trial(problem, "g1", 0, 10, 0)
    model = PlumeModel(1.0, 10.0, 100.0)
    synthetic_searches(model, model, searches=1, seed=0)
    poses = start_poses(config, "corner", 0, 2, np.random.default_rng(0))
    surge_cast_episode(inst.tape, inst.world, poses, 20, True)
    pset = osl_primitives(team=False)
    genome = random_tree(pset, np.random.default_rng(0), 3, "full")
    ReferenceEpisode(pset, genome, inst, poses[:1], 0, True).run()


GROUPS = {"runs": lambda: [warm_run(name, o) for name, o in RUNS.values()],
          "rest": warm_rest}


def main(groups: list[str]) -> None:
    for group in groups or list(GROUPS):
        t = time.perf_counter()
        GROUPS[group]()
        print(f"numba kernels of {group!r} warm in {time.perf_counter() - t:.1f} s",
              flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
