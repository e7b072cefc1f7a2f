"""`plumeforge worker`: worker processes for a coordinator anywhere on the network."""

from __future__ import annotations

import os
from typing import Annotated

import typer

__all__ = ["register"]


def register(app: typer.Typer, bench: typer.Typer) -> None:
    @app.command()
    def worker(
        connect: Annotated[str, typer.Option("--connect", help="router endpoint, tcp/HOST:PORT")]
        = "tcp/127.0.0.1:7447",
        processes: Annotated[int, typer.Option("--processes", min=1, max=1024,
                                               help="worker processes (default: cores)")]
        = os.cpu_count() or 1,
        prefix: Annotated[str, typer.Option("--prefix", help="key prefix of the deployment")]
        = "plumeforge",
        log_level: Annotated[str, typer.Option("--log-level")] = "INFO",
        zenoh_config: Annotated[str | None, typer.Option(
            "--zenoh-config", help="Zenoh JSON5 file merged under the session (auth, TLS)")]
        = None,
    ) -> None:
        """Evaluate jobs for a coordinator; join and leave at any time (SIGTERM exits cleanly)."""
        from workers import run_workers

        raise typer.Exit(run_workers(connect, processes, prefix, log_level, zenoh_config))
