"""GP commands: the classic-benchmark campaign that validates the engine."""

from __future__ import annotations

import json
import statistics
from typing import Annotated, Literal

import typer

# common.gp.benchmarks: PROBLEMS and the algorithms of run_trial (tests/test_cli_help.py
# checks they agree; the CLI does not import common.gp until a command runs)
Problem = Literal["santa_fe", "los_altos", "koza1", "koza3", "paige1", "keijzer12"]
Algorithm = Literal["sgp", "g1", "gr", "gh"]


def gp_benchmark(
    problem: Annotated[Problem, typer.Option("--problem",
                                             help="the chapter-3 benchmark (docs/gp.md)")]
    = "santa_fe",
    algorithm: Annotated[Algorithm, typer.Option(
        "--algorithm", help="standard GP (sgp), or GSynGP "
        "crossover taking 1 step (g1), a random number (gr) or half (gh) of the distance "
        "towards the other parent (docs/gp.md)")] = "g1",
    trials: Annotated[int, typer.Option("--trials", min=1, help="independent trials")] = 10,
    generations: Annotated[int, typer.Option("--generations", min=0,
                                             help="generations after the initial one")] = 100,
    population: Annotated[int, typer.Option("--population", min=10, help="individuals")] = 500,
    seed: Annotated[int, typer.Option("--seed", min=0, help="trial i uses seed+i")] = 0,
    as_json: Annotated[bool, typer.Option("--json", help="one JSON object per trial")] = False,
) -> None:
    """Run SGP or a GSynGP variant on a GP benchmark; print per-trial results and medians.

    The same --seed gives every algorithm the same trial seeds (and the same
    regression datasets), as the thesis's paired comparisons need.
    """
    from common.gp.benchmarks import REGRESSION_TARGETS, run_trial

    rows = []
    train: list[float] = []
    tests: list[float] = []
    sizes: list[float] = []
    for i in range(trials):
        r = run_trial(problem, algorithm, generations, population, seed + i)
        row = {"trial": i, "seed": seed + i, "best_train": r.best_train,
               "best_test": r.best_test, "mean_final_size": round(r.mean_final_size, 2),
               "best_size": r.best_size, "mean_steps": round(r.mean_steps, 3),
               "wall_s": round(r.wall_s, 2)}
        rows.append(row)
        train.append(r.best_train)
        sizes.append(round(r.mean_final_size, 2))
        if r.best_test is not None:
            tests.append(r.best_test)
        if as_json:
            typer.echo(json.dumps(row))
        else:
            unit = "MSE" if problem in REGRESSION_TARGETS else "pellets left"
            test = "" if r.best_test is None else f", test {r.best_test:.6g} {unit}"
            typer.echo(f"trial {i} seed {seed + i}: best train {r.best_train:.6g} {unit}{test}, "
                       f"mean final size {r.mean_final_size:.1f} nodes ({r.wall_s:.1f} s)")
    summary = {
        "problem": problem, "algorithm": algorithm, "trials": trials,
        "generations": generations, "population": population, "seed": seed,
        "median_best_train": statistics.median(train),
        "median_best_test": statistics.median(tests) if tests else None,
        "median_mean_final_size": statistics.median(sizes),
        "wall_s": round(sum(float(r["wall_s"] or 0.0) for r in rows), 2),
    }
    typer.echo(json.dumps(summary))


def register(app: typer.Typer, bench: typer.Typer) -> None:
    """Add this module's commands to the CLI (`bench`: the `plumeforge bench` group)."""
    app.command("gp-benchmark")(gp_benchmark)
