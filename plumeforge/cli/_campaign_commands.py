"""`plumeforge campaign run|report|submit|status|fetch`: the thesis's campaigns (cells ×
paired trials), here (`run --local`) or on a service (`submit`, over the REST API)."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, overload

import typer

from plumeforge.cli._client import DEFAULT_URL, TokenOpt, UrlOpt, _call

if TYPE_CHECKING:
    from common.campaign import AnyCampaign, BenchmarkCampaign, CampaignConfig

__all__ = ["register"]

campaign_app = typer.Typer(help="Campaigns: cells x paired trials, statistics and reports "
                                "(docs/campaigns.md).", no_args_is_help=True)


@overload
def _load(campaign: str) -> CampaignConfig: ...
@overload
def _load(campaign: str, any_kind: bool) -> AnyCampaign: ...
def _load(campaign: str, any_kind: bool = False) -> AnyCampaign:
    """The campaign config (an evolution campaign unless `any_kind`), or a usage error."""
    from common.campaign import load_any_campaign, load_campaign
    from common.config import ConfigError

    try:
        return load_any_campaign(campaign) if any_kind else load_campaign(campaign)
    except (ConfigError, ValueError) as err:
        raise typer.BadParameter(str(err), param_hint="CAMPAIGN") from None


@campaign_app.command("run")
def campaign_run(
    campaign: Annotated[str, typer.Argument(help="a bundled campaign ({campaigns}; "
                                            "`plumeforge campaigns` describes them) or a "
                                            "YAML file")],
    local: Annotated[bool, typer.Option("--local", help="run here, without a service "
                                        "(required; `campaign submit` sends it to one)")]
    = False,
    out: Annotated[Path | None, typer.Option("--out", help="report directory",
                                             show_default="build/campaigns/NAME")] = None,
    processes: Annotated[int | None, typer.Option("--processes", min=1, help="evaluating "
                                                  "processes", show_default="one per core")]
    = None,
    concurrency: Annotated[int, typer.Option("--concurrency", min=1, help="runs evolving at "
                                             "once")] = 4,
    as_json: Annotated[bool, typer.Option("--json", help="print a JSON summary last")] = False,
) -> None:
    """Run a campaign here: evolve every trial of every cell, validate each trial's best,
    write the report (`campaign submit` sends it to a running `plumeforge up` instead)."""
    from common.campaign import BenchmarkCampaign, write_campaign_report

    if not local:
        raise typer.BadParameter("`campaign run` runs here: give --local (`campaign submit` "
                                 "sends one to a service)", param_hint="--local")
    config = _load(campaign, any_kind=True)
    out_dir = out or Path("build") / "campaigns" / config.name
    workers = max(1, processes or os.cpu_count() or 1)
    if isinstance(config, BenchmarkCampaign):
        rows = _run_benchmarks(config, workers)
    else:
        rows = _run_evolution(config, workers, concurrency)
    written = write_campaign_report(config, rows, out_dir)
    failed = sum(r["status"] != "finished" for r in rows)
    typer.echo(f"{len(rows)} rows ({failed} not finished); report: {written['report.html']}")
    if as_json:
        typer.echo(json.dumps({"campaign": config.name, "runs": len(rows), "failed": failed,
                               "out": str(out_dir),
                               "files": {k: str(v) for k, v in written.items()}}))


def _run_benchmarks(config: BenchmarkCampaign, processes: int) -> list[dict[str, Any]]:
    from common.campaign import run_benchmark_campaign
    from plumeforge.cli._output import progress

    with progress(f"{config.name}: trials", len(config.cells()) * config.trials,
                  stderr=True) as update:
        return run_benchmark_campaign(config, processes, lambda done, total: update(done, ""))


def _run_evolution(config: CampaignConfig, workers: int,
                   concurrency: int) -> list[dict[str, Any]]:
    from plumeforge.cli._output import progress
    from plumeforge.local import local_coordinator
    from services.campaigns import evolved_runs, run_campaign
    with local_coordinator(workers=workers, processes=workers if workers > 1 else 0) as coord, \
            progress(f"{config.name}: runs", evolved_runs(config), stderr=True) as update:
        return run_campaign(coord, config, concurrency=concurrency,
                            on_progress=lambda p: update(p["done"], _progress_info(p)))


@campaign_app.command("report")
def campaign_report(
    results: Annotated[Path, typer.Argument(help="a directory `campaign run` wrote")],
    out: Annotated[Path | None, typer.Option("--out", help="where to write",
                                             show_default="RESULTS")] = None,
    statistics: Annotated[str | None, typer.Option(
        "--statistics", help="a campaign ({campaigns}, or a YAML file) whose comparisons, alpha, "
        "normality and wilcoxon settings to use instead of the stored ones; its cells "
        "must be the same")] = None,
) -> None:
    """Recompute the statistics and write the report again from a run's raw results."""
    from common.campaign import (
        load_any_campaign,
        read_campaign_results,
        with_statistics_of,
        write_campaign_report,
    )
    from common.config import ConfigError

    try:
        config, rows = read_campaign_results(results)
    except (ConfigError, ValueError) as err:
        raise typer.BadParameter(str(err), param_hint="RESULTS") from None
    if statistics is not None:
        try:
            config = with_statistics_of(config, load_any_campaign(statistics))
        except (ConfigError, ValueError) as err:
            raise typer.BadParameter(str(err), param_hint="--statistics") from None
    written = write_campaign_report(config, rows, out or results)
    typer.echo(f"report: {written['report.html']}")


@campaign_app.command("submit")
def campaign_submit(
    campaign: Annotated[str, typer.Argument(help="a bundled campaign ({campaigns}) or a YAML "
                                            "file, read here")],
    url: UrlOpt = DEFAULT_URL, token: TokenOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the campaign as JSON")] = False,
) -> None:
    """Send a campaign to a running `plumeforge up` and print its id (`campaign run NAME
    --local` runs it here instead); its base experiment is read here and sent whole."""
    config = _load(campaign)
    body = config.model_copy(update={"base": config.base_experiment().model_dump(mode="json")})
    created = _call(url, token, "POST", "/api/campaigns", json=body.model_dump(mode="json"))
    if as_json:
        typer.echo(json.dumps(created))
    else:
        progress = created["progress"]
        typer.echo(f"campaign {created['campaign_id']} ({created['name']}): "
                   f"{progress['total']} runs")


@campaign_app.command("status")
def campaign_status(
    campaign_id: Annotated[str, typer.Argument(help="the id `campaign submit` printed")],
    url: UrlOpt = DEFAULT_URL, token: TokenOpt = None,
    wait: Annotated[bool, typer.Option("--wait", help="follow until the campaign ends")]
    = False,
    as_json: Annotated[bool, typer.Option("--json", help="print the last state as JSON")]
    = False,
) -> None:
    """Runs done of the total, evaluations per second and ETA (followed with --wait)."""
    from plumeforge.cli._output import progress

    state = _call(url, token, "GET", f"/api/campaigns/{campaign_id}")
    if wait:
        with progress(f"{state['name']}: runs", state["progress"]["total"],
                      stderr=True) as update:
            while True:
                p = state["progress"]
                update(p["done"], _progress_info(p))
                if state["status"] != "running":
                    break
                time.sleep(2.0)
                state = _call(url, token, "GET", f"/api/campaigns/{campaign_id}")
    p = state["progress"]
    if as_json:
        typer.echo(json.dumps({k: state[k] for k in ("campaign_id", "name", "status")}
                              | {"progress": p}))
    else:
        typer.echo(f"campaign {campaign_id} ({state['name']}) {state['status']}: "
                   f"{p['done']}/{p['total']} runs done, {p['failed']} failed; "
                   f"{_progress_info(p)}")


def _progress_info(p: dict[str, Any]) -> str:
    rate = "-" if p["evaluations_per_s"] is None else f"{p['evaluations_per_s']:.0f}"
    eta = "-" if p["eta_s"] is None else f"{p['eta_s'] / 60:.1f} min"
    return f"{p['running']} running, {rate} evaluations/s, ETA {eta}"


@campaign_app.command("fetch")
def campaign_fetch(
    campaign_id: Annotated[str, typer.Argument(help="the id `campaign submit` printed")],
    out: Annotated[Path, typer.Option("--out", help="the report directory to write")],
    url: UrlOpt = DEFAULT_URL, token: TokenOpt = None,
) -> None:
    """Write a service campaign's report here (its finished trials so far), as `campaign
    run --local` does; `campaign report` reads the directory again later."""
    from common.campaign import CampaignConfig, write_campaign_report

    state = _call(url, token, "GET", f"/api/campaigns/{campaign_id}")
    rows = _call(url, token, "GET", f"/api/campaigns/{campaign_id}/runs")
    written = write_campaign_report(CampaignConfig.model_validate(state["config"]), rows, out)
    typer.echo(f"{len(rows)} trials; report: {written['report.html']}")


def bench_campaign_command(
    trials: Annotated[int, typer.Option("--trials", min=1, help="trials in the cell")] = 30,
    population: Annotated[int, typer.Option("--population", min=10, help="individuals")] = 500,
    generations: Annotated[int, typer.Option("--generations", min=1)] = 100,
    workers: Annotated[int, typer.Option("--workers", min=1, help="local worker "
                                         "processes")] = 2,
    environment: Annotated[str, typer.Option("--environment", help="environment: "
                                             "{environments}, or a YAML file")] = "stable",
    start: Annotated[str, typer.Option("--start", help="start region of the environment: "
                                       "{starts}")] = "corner",
    concurrency: Annotated[int, typer.Option("--concurrency", min=1, help="runs evolving "
                                             "at once")] = 4,
    as_json: Annotated[bool, typer.Option("--json", help="end with one JSON line")] = False,
) -> None:
    """A chapter-4 cell (30 trials of G1, F2 x 3) on the service: cell_minutes, and the
    pool_busy_fraction while it runs (plumeforge/cli/_bench_campaign.py)."""
    from plumeforge.cli._bench_campaign import bench_campaign
    from plumeforge.cli._output import print_figures

    print_figures(bench_campaign(trials, population, generations, workers, environment,
                                 start, concurrency), as_json)


def register(app: typer.Typer, bench: typer.Typer) -> None:
    """Add the `campaign` group to the CLI, and `bench campaign`."""
    app.add_typer(campaign_app, name="campaign")
    bench.command("campaign")(bench_campaign_command)
