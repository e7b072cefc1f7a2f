"""The command-line client of the REST API (httpx): submit, runs, watch, best, workers, and
the run side of `validate` (`validate_run`).

Every command takes ``--url`` (default ``$PLUMEFORGE_URL`` or
http://127.0.0.1:8000) and ``--token`` (default ``$PLUMEFORGE_API_TOKEN``).
An error answer of the API is printed as the API words it (field, value,
what is allowed) and exits 1.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from typing import Annotated, Any, Literal

import typer

__all__ = ["register", "sse_events", "validate_run"]

# services.store.RunStatus (not imported: services.store costs most of a second to import;
# tests/test_cli_help.py checks the two agree)
RunStatus = Literal["queued", "running", "paused", "cancelled", "finished", "failed"]
RunArg = Annotated[str, typer.Argument(metavar="RUN", help="a run id (`plumeforge runs` lists "
                                       "them)")]
JsonOpt = Annotated[bool, typer.Option("--json", help="print it as JSON")]

UrlOpt = Annotated[str, typer.Option("--url", envvar="PLUMEFORGE_URL",
                                     help="the API of a `plumeforge up`")]
TokenOpt = Annotated[str | None, typer.Option("--token", envvar="PLUMEFORGE_API_TOKEN",
                                              help="Bearer token for changes")]
DEFAULT_URL = "http://127.0.0.1:8000"


def _client(url: str, token: str | None) -> Any:
    import httpx

    headers = {"Authorization": f"Bearer {token}"} if token else {}
    return httpx.Client(base_url=url.rstrip("/"), headers=headers, timeout=30.0)


def _call(url: str, token: str | None, method: str, path: str, **kw: Any) -> Any:
    """One request; an error answer (or no server) ends the command with its message."""
    import httpx

    with _client(url, token) as c:
        try:
            r = c.request(method, path, **kw)
        except httpx.TransportError as err:
            typer.echo(f"cannot reach {url}: {err} (is `plumeforge up` running?)", err=True)
            raise typer.Exit(1) from None
    if r.status_code >= 400:
        try:
            problems = r.json()["detail"]
            lines = [f"{'.'.join(map(str, p.get('loc', [])))} = {p.get('input')!r}: "
                     f"{p.get('msg')}" for p in problems]
        except (ValueError, KeyError, TypeError, AttributeError):
            lines = [r.text]
        typer.echo(f"error {r.status_code}: " + "\n  ".join(lines), err=True)
        raise typer.Exit(1)
    return r.json() if r.content else None


def sse_events(url: str, run_id: str | None = None,
               timeout_s: float | None = None) -> Iterator[tuple[str, dict[str, Any]]]:
    """(kind, data) of each event of GET /api/events, as they come; ("open", {}) first,
    once the stream is subscribed."""
    import httpx

    params = {"run_id": run_id} if run_id else {}
    with (httpx.Client(base_url=url.rstrip("/"), timeout=httpx.Timeout(timeout_s, connect=10))
          as c, c.stream("GET", "/api/events", params=params) as r):
        kind, data = "message", ""
        for line in r.iter_lines():
            if line.startswith(": connected"):
                yield "open", {}
            elif line.startswith("event:"):
                kind = line[6:].strip()
            elif line.startswith("data:"):
                data += line[5:].strip()
            elif not line and data:
                yield kind, json.loads(data)
                kind, data = "message", ""


def _load_experiment_json(experiment: str) -> dict[str, Any]:
    from common.config import ConfigError, load_experiment

    try:
        return load_experiment(experiment).model_dump(mode="json")
    except ConfigError as err:
        raise typer.BadParameter(str(err), param_hint="EXPERIMENT") from None


def _print_validation(v: dict[str, Any]) -> None:
    from plumeforge.cli._output import validation_text

    typer.echo(validation_text(v))


def _watch(url: str, token: str | None, run: dict[str, Any]) -> dict[str, Any]:
    """Progress over the run's generations until it ends (a bar on a terminal, a line per
    generation elsewhere, those done before it started included); returns the final run."""
    from plumeforge.cli._output import generation_info, progress
    from services.store import FINISHED_STATUSES

    run_id, total = run["run_id"], run["generations"]
    shown = -1  # the last generation shown
    with progress(f"run {run_id}", total) as update:
        def show(generation: dict[str, Any]) -> None:
            nonlocal shown
            if generation["generation"] > shown:
                shown = generation["generation"]
                update(shown + 1, generation_info(generation))

        for kind, data in sse_events(url, run_id):
            if kind == "open":  # subscribed: whatever happened before is in the store now
                for generation in _call(url, token, "GET", f"/api/runs/{run_id}/generations",
                                        params={"after": shown}):
                    show(generation)
                run = _call(url, token, "GET", f"/api/runs/{run_id}")
                if run["status"] in FINISHED_STATUSES:
                    break
            elif kind == "generation":
                show(data)
            elif kind == "run_status" and data["status"] in FINISHED_STATUSES:
                break
    return run


def validate_run(url: str, token: str | None, run_id: str, instances: int,
                 as_json: bool) -> None:
    """`validate RUN`: the server validates the run's best on `instances` instances."""
    job = _call(url, token, "POST", f"/api/runs/{run_id}/validations",
                json={"instances": instances})
    typer.echo(f"validating the best of run {run_id} on {instances} instance(s) "
               f"(validation {job['validation_id']})...", err=True)
    while job["status"] == "running":
        time.sleep(0.5)
        job = _call(url, token, "GET", f"/api/runs/{run_id}/validations/{job['validation_id']}")
    if job["status"] != "finished":
        typer.echo(f"validation failed: {job['error']}", err=True)
        raise typer.Exit(1)
    if as_json:
        typer.echo(json.dumps(job["result"]))
    else:
        _print_validation(job["result"])


def register(app: typer.Typer, bench: typer.Typer) -> None:
    @app.command()
    def submit(experiment: Annotated[str, typer.Argument(
                   help="a bundled experiment ({experiments}) or a YAML file, read here")],
               url: UrlOpt = DEFAULT_URL, token: TokenOpt = None,
               watch: Annotated[bool, typer.Option("--watch", help="follow it to the end")]
               = False) -> None:
        """Send an experiment to a running `plumeforge up` and print the run id (`evolve
        EXPERIMENT --local` runs it here instead)."""
        run = _call(url, token, "POST", "/api/runs", json=_load_experiment_json(experiment))
        typer.echo(run["run_id"])
        if watch:
            _watch(url, token, run)

    @app.command()
    def runs(url: UrlOpt = DEFAULT_URL, token: TokenOpt = None,
             status: Annotated[RunStatus | None, typer.Option(
                 "--status", help="only the runs in this state")] = None,
             as_json: JsonOpt = False) -> None:
        """List the runs of a `plumeforge up`."""
        page = _call(url, token, "GET", "/api/runs",
                     params={"status": status} if status else {})
        if as_json:
            typer.echo(json.dumps(page["runs"]))
            return
        for r in page["runs"]:
            best = "" if r["best_fitness"] is None else f"  best {r['best_fitness']:.4f}"
            typer.echo(f"{r['run_id']}  {r['name']:24s} {r['status']:9s} "
                       f"{r['generations_done']}/{r['generations']}{best}")

    @app.command()
    def watch(run_id: RunArg,
              url: UrlOpt = DEFAULT_URL, token: TokenOpt = None) -> None:
        """Follow a run (progress by generation, best fitness, evaluations/s) until it ends."""
        _watch(url, token, _call(url, token, "GET", f"/api/runs/{run_id}"))
        run = _call(url, token, "GET", f"/api/runs/{run_id}")
        typer.echo(f"run {run_id}: {run['status']}, {run['generations_done']} generation(s)")

    @app.command()
    def best(run_id: RunArg,
             url: UrlOpt = DEFAULT_URL, token: TokenOpt = None,
             plain: Annotated[bool, typer.Option("--plain", help="with introns")] = False,
             as_json: JsonOpt = False) -> None:
        """The best controller of a run, rendered (introns removed unless --plain)."""
        ind = _call(url, token, "GET", f"/api/runs/{run_id}/best")
        if as_json:
            typer.echo(json.dumps(ind))
            return
        typer.echo(f"# generation {ind['generation']}, index {ind['index']}, fitness "
                   f"{ind['fitness']:.4f}")
        typer.echo(ind["code"] if plain else ind["code_simplified"])

    @app.command()
    def workers(url: UrlOpt = DEFAULT_URL, token: TokenOpt = None,
                as_json: JsonOpt = False) -> None:
        """Workers of a `plumeforge up`: live and past, throughput, jobs in flight."""
        out = _call(url, token, "GET", "/api/workers")
        if as_json:
            typer.echo(json.dumps(out))
            return
        for w in out["workers"]:
            typer.echo(f"{w['worker_id']:24s} {w['host']:16s} {'live' if w['live'] else 'left'}"
                       f"  {w['processes']} proc  {w['evaluations']} evals  "
                       f"{w['throughput_evals_per_s']:.1f}/s  {w['jobs_in_flight']} in flight")
        typer.echo(f"{out['live_processes']} live process(es), {out['jobs_pending']} job(s) "
                   f"pending, {out['jobs_in_flight']} in flight")
