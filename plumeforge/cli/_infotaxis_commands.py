"""Infotaxis commands: `plumeforge bench infotaxis`."""

from __future__ import annotations

from typing import Annotated

import typer

from plumeforge.cli._output import print_figures


def bench_infotaxis_command(
    as_json: Annotated[bool, typer.Option("--json", help="end with one JSON line")] = False,
    repeats: Annotated[int, typer.Option("--repeats", min=1, help="timed repeats")] = 5,
    steps: Annotated[int, typer.Option("--steps", min=100, help="Infotaxis steps timed")]
    = 20_000,
    episodes: Annotated[int, typer.Option("--episodes", min=1, help="600 s episodes per "
                                          "repeat")] = 30,
    synthetic: Annotated[bool, typer.Option(
        "--synthetic", help="add the synthetic-world sanity check (100 searches per model)")
    ] = False,
) -> None:
    """µs per Infotaxis step on a 40×40 grid and × real time of 600 s Infotaxis episodes."""
    from common.benchmarking import bench_infotaxis

    result = bench_infotaxis(repeats=repeats, steps=steps, episodes=episodes,
                             synthetic=synthetic)
    print_figures(result, as_json)


def register(app: typer.Typer, bench: typer.Typer) -> None:
    """Add this module's commands to the CLI (`bench`: the `plumeforge bench` group)."""
    bench.command("infotaxis")(bench_infotaxis_command)
