"""How the commands print their figures and validations."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import typer

__all__ = ["FIGURE_HELP", "generation_info", "print_figures", "progress", "validation_text"]

FIGURE_HELP = "figure to write: PNG (200 dpi), SVG or PDF, by its extension"


def print_figures(result: dict[str, Any], as_json: bool) -> None:
    """One `key value` line per figure (keys aligned), then the JSON line if asked for."""
    width = max(map(len, result), default=0)
    for key, value in result.items():
        typer.echo(f"{key:{width}s} {value}")
    if as_json:
        typer.echo(json.dumps(result))


def validation_text(summary: dict[str, Any]) -> str:
    """"success rate 80.0% (95% CI 49–94%) on 10 instance(s), median duration 212.5 s"
    (the Wilson interval when the summary has it, the duration only when a search
    succeeded)."""
    duration, low = summary.get("median_duration_s"), summary.get("success_ci_low")
    interval = (f" (95% CI {100 * low:.0f}–{100 * summary['success_ci_high']:.0f}%)"
                if low is not None else "")
    return (f"success rate {summary['success_rate']:.1%}{interval} on {summary['instances']} "
            "instance(s)" + (f", median duration {duration:.1f} s" if duration is not None
                             else ", no successful search"))


def generation_info(generation: dict[str, Any]) -> str:
    """What one generation record (an SSE event or a GET .../generations row) says."""
    rate = generation["evaluations"] / max(generation["seconds"], 1e-9)
    best, size = generation["best_fitness"], generation["mean_size"]
    return (f"best {'-' if best is None else f'{best:.4f}'}, mean size "
            f"{'-' if size is None else f'{size:.1f}'}, {rate:,.0f} evaluations/s")


@contextmanager
def progress(description: str, total: int, *, completed: int = 0,
             stderr: bool = False) -> Iterator[Callable[[int, str], None]]:
    """`update(done, info)` for a task of `total` steps: a rich bar on a terminal; on a
    pipe or a file (`plumeforge watch RUN | cat`, a log), one plain line each time `done`
    moves, e.g. "run 3f2a: 4/30  best 0.6123, ...", so nothing waits for a terminal."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(stderr=stderr)
    if console.is_terminal:
        with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                      TextColumn("{task.fields[info]}"), TimeElapsedColumn(),
                      console=console) as bar:
            task = bar.add_task(description, total=total, completed=completed, info="")

            def advance(done: int, info: str = "") -> None:
                bar.update(task, completed=done, info=info)

            yield advance
        return
    stream = sys.stderr if stderr else sys.stdout
    last = completed

    def line(done: int, info: str = "") -> None:
        nonlocal last
        if done != last:
            last = done
            print(f"{description}: {done}/{total}" + (f"  {info}" if info else ""),
                  file=stream, flush=True)

    yield line
