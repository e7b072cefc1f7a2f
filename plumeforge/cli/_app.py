"""Assembly of the typer application: every command module registers its commands.

The composition root: the commands of common/ (simulator, controllers, GP,
local evolution), of services/ (the stack, the REST client) and of workers/
all hang on one `app` here, so no library package imports another's CLI.
"""

from __future__ import annotations

import typer

from plumeforge.cli import (
    _bench_api,
    _campaign_commands,
    _client,
    _controller_commands,
    _gp_commands,
    _infotaxis_commands,
    _listing_commands,
    _service_commands,
    _sim_commands,
    _worker_commands,
)
from plumeforge.cli._help import Group

__all__ = ["build_app", "main"]

_MODULES = (_sim_commands, _controller_commands, _gp_commands, _infotaxis_commands,
            _service_commands, _client, _worker_commands, _campaign_commands,
            _listing_commands, _bench_api)


def build_app() -> typer.Typer:
    """The `plumeforge` command line with every command registered."""
    app = typer.Typer(
        name="plumeforge",
        cls=Group,  # every command's help without Python types (plumeforge/cli/_help.py)
        help="Evolve robot odour-search strategies on a fast filament-plume simulator.",
        no_args_is_help=True,
        add_completion=False,
    )
    bench = typer.Typer(help="Benchmarks that print their figures.", no_args_is_help=True)
    app.add_typer(bench, name="bench")
    for module in _MODULES:
        module.register(app, bench)
    return app


def main() -> None:
    """Console-script entry point (`plumeforge`, `python -m plumeforge`)."""
    build_app()()
