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
    """Evolve, print the best controller rendered and simplified, validate it."""
    from common.config import ConfigError, load_experiment
    from common.controllers import write_controller
    from common.controllers._compile import compile_controller
    from common.controllers._evaluation import validate
    from common.evolution import (
        LocalEvaluator,
        evolve,
        genome_of_payload,
        payload_sha256,
        population_sha256,
        scenario_of,
    )
    from common.gp import render, simplify

    try:
        exp = load_experiment(experiment)
        scenario = scenario_of(exp)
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
    pset = result.engine.pset
    genome = genome_of_payload(pset, result.best)
    best = simplify(pset, genome)
    typer.echo(f"best fitness {result.best_fitness:.6f} ({len(genome)} nodes, "
               f"{len(best)} after removing introns), {evolve_s:.1f} s")
    typer.echo(render(pset, best))
    v = validate(compile_controller(pset, genome), scenario, exp.validation_instances)
    summary = v.summary()
    typer.echo(f"validation on {exp.validation_instances} instances of {exp.environment}/"
               f"{exp.start}: success {summary['success_rate']:.1%}, median duration "
               f"{summary['median_duration_s']} s")
    sha = payload_sha256(result.best)
    if save is not None:
        write_controller(save, pset, best, header=f"evolved by plumeforge: {exp.name}, "
                         f"seed {exp.seed}, fitness {result.best_fitness:.6f}, sha256 {sha}")
        typer.echo(f"wrote {save}")
    if as_json:
        typer.echo(json.dumps({
            "experiment": exp.name, "best_fitness": result.best_fitness,
            "validation_success_rate": summary["success_rate"],
            "validation_median_duration_s": summary["median_duration_s"],
            "best_size": len(genome), "genome_sha256": sha,
            "population_sha256": population_sha256(result.engine, result.state),
            "generations": exp.generations, "seconds": round(evolve_s, 2),
            "history": [s.to_dict() for s in result.history],
        }))
