"""Assembly of the typer application."""

from __future__ import annotations

from importlib.metadata import entry_points

import typer

app = typer.Typer(
    name="plumeforge",
    help="Evolve robot odour-search strategies on a fast filament-plume simulator.",
    no_args_is_help=True,
    add_completion=False,
)

bench_app = typer.Typer(help="Benchmarks that print their figures.", no_args_is_help=True)
app.add_typer(bench_app, name="bench")


def main() -> None:
    """Console-script entry point."""
    # Importing the command modules registers their commands on `app`.
    from common.cli import (
        _controller_commands,  # noqa: F401
        _gp_commands,  # noqa: F401
        _infotaxis_commands,  # noqa: F401
        _sim_commands,  # noqa: F401
    )

    # Service and worker commands register themselves through an entry point, so
    # that common/ never imports services/ or workers/ (ARCHITECTURE.md).
    for entry in entry_points(group="plumeforge.commands"):
        entry.load()(app)
    app()
