"""`plumeforge campaign run|report`: the thesis's campaigns (cells × paired trials)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

if TYPE_CHECKING:
    from common.campaign import CampaignConfig

__all__ = ["register"]

campaign_app = typer.Typer(help="Campaigns: cells x paired trials, statistics and reports "
                                "(docs/campaigns.md).", no_args_is_help=True)


def _load(campaign: str) -> CampaignConfig:
    from common.campaign import load_campaign
    from common.config import ConfigError

    try:
        return load_campaign(campaign)
    except (ConfigError, ValueError) as err:
        raise typer.BadParameter(str(err), param_hint="CAMPAIGN") from None


@campaign_app.command("run")
def campaign_run(
    campaign: Annotated[str, typer.Argument(help="a bundled campaign (configs/campaigns: "
                                            "smoke, ...) or a YAML file")],
    local: Annotated[bool, typer.Option("--local", help="run here, without a service "
                                        "(required for now)")] = False,
    out: Annotated[Path | None, typer.Option("--out", help="report directory [default: "
                                             "build/campaigns/NAME]")] = None,
    processes: Annotated[int | None, typer.Option("--processes", min=1, help="evaluating "
                                                  "processes [default: one per core]")] = None,
    concurrency: Annotated[int, typer.Option("--concurrency", min=1, help="runs evolving at "
                                             "once")] = 4,
    as_json: Annotated[bool, typer.Option("--json", help="print a JSON summary last")] = False,
) -> None:
    """Evolve every trial of every cell, validate each trial's best, write the report."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from common.campaign import write_campaign_report
    from plumeforge.local import local_coordinator
    from services.campaigns import CampaignProgress, run_campaign

    if not local:
        raise typer.BadParameter("campaigns run with --local for now (no service route yet)",
                                 param_hint="--local")
    config = _load(campaign)
    out_dir = out or Path("build") / "campaigns" / config.name
    workers = max(1, processes or os.cpu_count() or 1)
    total = len(config.cells()) * config.trials
    with local_coordinator(workers=workers, processes=workers if workers > 1 else 0) as coord, \
            Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                     TextColumn("{task.fields[rate]} eval/s  ETA {task.fields[eta]}"),
                     TimeElapsedColumn(), console=Console(stderr=True)) as bar:
        task = bar.add_task(f"{config.name}: runs", total=total, rate="-", eta="-")

        def show(p: CampaignProgress) -> None:
            eta = "-" if p.eta_s is None else f"{p.eta_s / 60:.1f} min"
            bar.update(task, completed=p.done, rate=f"{p.evaluations_per_s:.0f}", eta=eta)

        rows = run_campaign(coord, config, concurrency=concurrency, on_progress=show)
    written = write_campaign_report(config, rows, out_dir)
    failed = sum(r["status"] != "finished" for r in rows)
    typer.echo(f"{len(rows)} runs ({failed} not finished); report: {written['report.html']}")
    if as_json:
        typer.echo(json.dumps({"campaign": config.name, "runs": len(rows), "failed": failed,
                               "out": str(out_dir),
                               "files": {k: str(v) for k, v in written.items()}}))


@campaign_app.command("report")
def campaign_report(
    results: Annotated[Path, typer.Argument(help="a directory `campaign run` wrote")],
    out: Annotated[Path | None, typer.Option("--out", help="where to write [default: the "
                                             "same directory]")] = None,
) -> None:
    """Recompute the statistics and write the report again from a run's raw results."""
    from common.campaign import read_campaign_results, write_campaign_report
    from common.config import ConfigError

    try:
        config, rows = read_campaign_results(results)
    except (ConfigError, ValueError) as err:
        raise typer.BadParameter(str(err), param_hint="RESULTS") from None
    written = write_campaign_report(config, rows, out or results)
    typer.echo(f"report: {written['report.html']}")


def register(app: typer.Typer, bench: typer.Typer) -> None:
    """Add the `campaign` group to the CLI."""
    app.add_typer(campaign_app, name="campaign")
