"""How long each bundled experiment takes on this machine with `evolve NAME --local`.

For every configs/experiments/*.yaml, on one `plumeforge.local` coordinator (the run
loop `evolve --local` runs, P worker threads handing jobs to a spawned pool of P
processes; started once, with one small run of each method's kernels first, so the
pool's start and the kernels' warm-up are paid once, outside the figures):

1. a probe: generation 0 of the experiment at population min(population, --probe=10),
   then the validation of its best on the experiment's `validation_instances` (timed from
   the generation's commit to the end of the run);
2. when the probe says a generation at the experiment's population fits in `--budget`
   seconds: 2 generations at that population, and generation 1's seconds is the figure
   per generation (generation 0 has no variation and no cached elite). Otherwise the
   probe's seconds per individual × population is the figure (the table says "probe").

estimated total = generations × s/generation + validation. An estimate: evaluation
time changes as a run goes on (trees grow; searches that find the source end early;
the evaluation cache answers the elite and repeated genomes), so a real run can take
noticeably more or less.

    python bench/experiment_times.py [--processes 2] [--budget 60] [--probe 10] [--json]
                                     [NAME ...]
"""

from __future__ import annotations

import argparse
import json
import os
import queue
import sys
import time
from typing import Any

from common.config import ExperimentConfig, bundled_files, load_experiment
from plumeforge.local import local_coordinator


def _run(coordinator: Any, exp: ExperimentConfig) -> tuple[list[float], float]:
    """Each generation's seconds, and the seconds from the last commit to the run's end."""
    events = coordinator.subscribe()
    try:
        run_id = coordinator.submit(exp)
        last = time.perf_counter()
        while coordinator.busy():
            try:
                kind, data = events.get(timeout=0.05)
            except queue.Empty:
                continue
            if kind == "generation" and data["run_id"] == run_id:
                last = time.perf_counter()
        run = coordinator.wait(run_id)
        tail = time.perf_counter() - last
    finally:
        coordinator.unsubscribe(events)
    if run.status != "finished":
        raise RuntimeError(f"{exp.name}: run {run.status}: {run.message}")
    return [g.seconds for g in coordinator.store.list_generations(run_id)], tail


def measure(coordinator: Any, name: str, budget_s: float, probe: int = 10) -> dict[str, Any]:
    exp = load_experiment(name)
    probe_pop = min(exp.population, probe)
    (probe_s,), validation_s = _run(coordinator, exp.model_copy(update={
        "population": probe_pop, "generations": 1}))
    per_generation = probe_s / probe_pop * exp.population
    measured = "probe"
    if per_generation <= budget_s and exp.generations > 1:
        seconds, _ = _run(coordinator, exp.model_copy(update={
            "generations": 2, "validation_instances": 1}))
        per_generation, measured = seconds[1], "generation 1"
    return {"experiment": name, "method": exp.method, "population": exp.population,
            "generations": exp.generations, "measured": measured,
            "s_per_generation": round(per_generation, 2),
            "validation_s": round(validation_s, 1),
            "estimated_total_s": round(exp.generations * per_generation + validation_s)}


def warm_up(coordinator: Any) -> None:
    """One small run per method: the pool's processes load the kernels they will use."""
    for name in ("quick", "ei_short", "idb_short", "gpi_short"):
        _run(coordinator, load_experiment(name).model_copy(update={
            "population": 10, "generations": 1, "evaluations": 1, "validation_instances": 1}))


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help="experiments (default: every bundled one)")
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--budget", type=float, default=60.0,
                        help="longest generation measured, seconds")
    parser.add_argument("--probe", type=int, default=10,
                        help="individuals of the probe generation (at least 10)")
    parser.add_argument("--json", action="store_true", help="one JSON line per experiment")
    args = parser.parse_args()
    names = args.names or [p.stem for p in bundled_files("experiments")]
    print(f"{len(names)} experiments, {args.processes} processes on {os.cpu_count()} cores",
          file=sys.stderr)
    header = (f"{'experiment':28s} {'method':6s} {'pop':>5s} {'gens':>4s} {'s/gen':>8s} "
              f"{'valid.':>7s} {'total':>8s}")
    if not args.json:
        print(header)
    with local_coordinator(workers=args.processes, processes=args.processes) as coordinator:
        warm_up(coordinator)
        for name in names:
            row = measure(coordinator, name, args.budget, max(10, args.probe))
            if args.json:
                print(json.dumps(row), flush=True)
                continue
            scaled = ("" if row["measured"] != "probe"
                      else f"  (probe: {max(10, args.probe)} individuals)")
            print(f"{name:28s} {row['method']:6s} {row['population']:5d} "
                  f"{row['generations']:4d} {row['s_per_generation']:8.1f} "
                  f"{row['validation_s']:6.1f}s {_duration(row['estimated_total_s']):>8s}"
                  f"{scaled}", flush=True)


if __name__ == "__main__":
    main()
