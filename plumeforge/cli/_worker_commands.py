"""`plumeforge worker`: worker processes for a coordinator anywhere on the network."""

from __future__ import annotations

import os
from typing import Annotated

import typer

from plumeforge.cli._service_commands import LOG_LEVEL_HELP, LogLevel

__all__ = ["register"]


def register(app: typer.Typer, bench: typer.Typer) -> None:
    @app.command()
    def worker(
        connect: Annotated[str, typer.Option("--connect", help="router endpoint, tcp/HOST:PORT")]
        = "tcp/127.0.0.1:7447",
        processes: Annotated[int, typer.Option(
            "--processes", parser=worker_processes, metavar="N|auto",
            help="worker processes: a number (1..1024), or auto: one per core not busy "
                 "now (cores minus the load average)", show_default="cores")]
        = os.cpu_count() or 1,
        prefix: Annotated[str, typer.Option("--prefix", help="key prefix of the deployment")]
        = "plumeforge",
        log_level: Annotated[LogLevel, typer.Option("--log-level", case_sensitive=False,
                                                    help=LOG_LEVEL_HELP)] = "INFO",
        zenoh_config: Annotated[str | None, typer.Option(
            "--zenoh-config", envvar="PLUMEFORGE_ZENOH_CONFIG",
            help="Zenoh JSON5 file merged under the session (auth, TLS)")] = None,
        nice: Annotated[int, typer.Option(
            "--nice", min=0, max=19, envvar="PLUMEFORGE_NICE",
            help="niceness added to the worker processes, which then run as batch work "
                 "(Linux SCHED_BATCH): the machine's own programs go first; 0: neither")]
        = 5,
    ) -> None:
        """Evaluate jobs for a coordinator; join and leave at any time (SIGTERM exits cleanly)."""
        from workers import run_workers

        typer.echo(f"{processes} worker process(es) for {connect}", err=True)
        raise typer.Exit(run_workers(connect, processes, prefix, log_level, zenoh_config,
                                     nice))


def free_cores() -> int:
    """Cores this process may use (its affinity) minus the 1-minute load average, at
    least 1: what `--processes auto` starts on a machine someone else is using too."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
        os.cpu_count() or 1)
    return max(1, cores - round(os.getloadavg()[0]))


def worker_processes(value: str | int) -> int:
    """`--processes`: a number in 1..1024, or auto (:func:`free_cores`)."""
    value = str(value)
    if value.strip().lower() == "auto":
        return free_cores()
    try:
        n = int(value)
    except ValueError:
        n = 0
    if not 1 <= n <= 1024:
        raise typer.BadParameter(f"{value!r}: give a number of processes in 1..1024, or auto",
                                 param_hint="--processes")
    return n
