"""`plumeforge evolve EXPERIMENT --local`: the service's run loop in this process.

The run goes through the same coordinator, run loop and workers as under
`plumeforge up` (plumeforge.local: an in-process transport, a memory store,
worker threads evaluating in a spawned process pool), so a local run and a
service run of one experiment give the same numbers by construction; a rich
progress bar follows the committed generations.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import typer

from plumeforge.cli._output import generation_info, progress, validation_text

__all__ = ["run_local"]


def _history(store: Any, run_id: str) -> list[dict[str, Any]]:
    """Each committed generation's statistics, as `evolve --json` has always printed them."""
    keys = ("generation", "best_fitness", "mean_fitness", "median_fitness", "mean_size",
            "best_size", "evaluations", "seconds")
    return [{**{k: getattr(g, k) for k in keys}, "diversity": g.extra.get("diversity"),
             "cache_hits": g.extra.get("cache_hits", 0)}
            for g in store.list_generations(run_id)]


def run_local(experiment: str, processes: int | None, as_json: bool, save: Path | None) -> None:
    """Evolve, print the best individual (trees without introns) and its validation.

    `save` writes what the method saves: a controller file for GP/GPI runs, a
    best-parameters JSON file (docs/infotaxis.md) for EI/IDB runs.
    """
    from common.config import ConfigError, load_experiment
    from common.evolution import method_of, payload_sha256, population_sha256
    from plumeforge.local import local_coordinator

    try:
        exp = load_experiment(experiment)
        method = method_of(exp)
    except (ConfigError, ValueError) as err:
        raise typer.BadParameter(str(err), param_hint="EXPERIMENT") from None
    workers = max(1, processes or os.cpu_count() or 1)
    t0 = time.perf_counter()
    # one worker per process; one alone evaluates in this process (no pool to start)
    pool = workers if workers > 1 else 0
    with local_coordinator(workers=workers, processes=pool) as coordinator, progress(
            f"{exp.name} ({workers} workers)", exp.generations, stderr=True) as update:
        events = coordinator.subscribe()
        run_id = coordinator.submit(exp)
        while coordinator.busy():
            try:
                kind, data = events.get(timeout=0.2)
            except Exception:  # queue.Empty
                continue
            if kind == "generation" and data["run_id"] == run_id:
                update(data["generation"] + 1, generation_info(data))
        run = coordinator.wait(run_id)
        evolve_s = time.perf_counter() - t0
        store = coordinator.store
        if run.status != "finished" or run.engine_state is None:
            typer.echo(f"run {run.status}: {run.message}", err=True)
            raise typer.Exit(1)
        state = method.loads(run.engine_state)
        best, best_fitness = method.best(state)
        summary = store.list_validations(run_id)[-1].summary
        history = _history(store, run_id)
        population = population_sha256(method, state)
    typer.echo(f"best fitness {best_fitness:.6f} ({method.headline(best)}), {evolve_s:.1f} s")
    typer.echo(method.describe(method.simplified(best)))
    typer.echo(f"validation on {exp.environment}/{exp.start}: {validation_text(summary)}")
    sha = payload_sha256(best)
    if save is not None:
        method.save(save, best, best_fitness, summary["success_rate"], f"sha256 {sha}")
        typer.echo(f"wrote {save}")
    if as_json:
        typer.echo(json.dumps({
            "experiment": exp.name, "best_fitness": best_fitness,
            "validation_success_rate": summary["success_rate"],
            "validation_median_duration_s": summary["median_duration_s"],
            "method": exp.method, "best": method.describe(best),
            "best_size": method.size(best), "genome_sha256": sha,
            "population_sha256": population, "generations": exp.generations,
            "seconds": round(evolve_s, 2), "history": history,
            "cache_hit_rate": round(sum(h["cache_hits"] for h in history)
                                    / max(1, sum(h["evaluations"] for h in history)), 4),
        }))
