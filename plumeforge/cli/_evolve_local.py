"""`plumeforge evolve EXPERIMENT --local`: evolution with a rich progress bar."""

from __future__ import annotations

import json
import time
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

__all__ = ["run_local"]


def run_local(experiment: str, processes: int | None, as_json: bool, save: Path | None) -> None:
    """Evolve, print the best individual (trees simplified), validate it.

    `save` writes what the method saves: a controller file for GP/GPI runs, a
    best-parameters JSON file (docs/infotaxis.md) for EI/IDB runs.
    """
    from common.config import ConfigError, load_experiment
    from common.controllers import validate
    from common.evolution import (
        LocalEvaluator,
        evolve,
        method_of,
        payload_sha256,
        population_sha256,
    )

    try:
        exp = load_experiment(experiment)
        method = method_of(exp)
        scenario = method.scenario
    except (ConfigError, ValueError) as err:
        raise typer.BadParameter(str(err), param_hint="EXPERIMENT") from None
    console = Console(stderr=True)
    t0 = time.perf_counter()
    with LocalEvaluator(exp, processes) as evaluator, Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
        TextColumn("best {task.fields[best]}  mean size {task.fields[size]}"),
        TimeElapsedColumn(), console=console, transient=False,
    ) as progress:
        task = progress.add_task(f"{exp.name} ({evaluator.processes} proc)",
                                 total=exp.generations, best="-", size="-")

        def tick(stats):  # type: ignore[no-untyped-def]
            progress.update(task, advance=1, best=f"{stats.best_fitness:.4f}",
                            size=f"{stats.mean_size:.1f}")

        result = evolve(exp, evaluator, tick)
    evolve_s = time.perf_counter() - t0
    engine = result.engine
    size = engine.size(result.best)
    typer.echo(f"best fitness {result.best_fitness:.6f} ({engine.headline(result.best)}), "
               f"{evolve_s:.1f} s")
    typer.echo(engine.describe(engine.simplified(result.best)))
    v = validate(engine.controller(result.best), scenario, exp.validation_instances)
    summary = v.summary()
    typer.echo(f"validation on {exp.validation_instances} instances of {exp.environment}/"
               f"{exp.start}: success {summary['success_rate']:.1%}, median duration "
               f"{summary['median_duration_s']} s")
    sha = payload_sha256(result.best)
    if save is not None:
        engine.save(save, result.best, result.best_fitness, summary["success_rate"],
                    f"sha256 {sha}")
        typer.echo(f"wrote {save}")
    if as_json:
        typer.echo(json.dumps({
            "experiment": exp.name, "best_fitness": result.best_fitness,
            "validation_success_rate": summary["success_rate"],
            "validation_median_duration_s": summary["median_duration_s"],
            "method": exp.method, "best": engine.describe(result.best),
            "best_size": size, "genome_sha256": sha,
            "population_sha256": population_sha256(result.engine, result.state),
            "generations": exp.generations, "seconds": round(evolve_s, 2),
            "history": [s.to_dict() for s in result.history],
        }))
