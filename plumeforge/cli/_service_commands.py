"""`plumeforge up`, `plumeforge router` and `plumeforge bench service`."""

from __future__ import annotations

import json
import logging
import os
import signal
import threading
from pathlib import Path
from typing import Annotated, Any, Literal

import typer

from plumeforge.cli._output import print_figures

__all__ = ["LogLevel", "register"]

LogLevel = Literal["DEBUG", "INFO", "WARNING", "ERROR"]
LOG_LEVEL_HELP = "what is logged (case-insensitive)"


def run_summary(store: Any, run_id: str) -> dict[str, Any]:
    """A run's outcome as JSON: per-generation best fitness and the population hash."""
    from common.config import ExperimentConfig
    from common.evolution import method_of, payload_sha256, population_sha256

    run = store.get_run(run_id)
    engine = method_of(ExperimentConfig.model_validate(run.experiment))
    gens = store.list_generations(run_id)
    out: dict[str, Any] = {"run_id": run_id, "experiment": run.name, "status": run.status,
                           "generations": len(gens),
                           "best_fitness": [g.best_fitness for g in gens]}
    if run.engine_state is not None:
        state = engine.loads(run.engine_state)
        out["population_sha256"] = population_sha256(engine, state)
        out["genome_sha256"] = payload_sha256(engine.best(state)[0])  # as `evolve --json`
    validations = store.list_validations(run_id)
    if validations:
        out["validation_success_rate"] = validations[-1].summary.get("success_rate")
    return out


def describe_run(store: Any, summary: dict[str, Any]) -> str:
    """A run's outcome for a person: status, fitness, validation, the best controller."""
    from common.config import ExperimentConfig
    from common.evolution import method_of

    run = store.get_run(summary["run_id"])
    lines = [f"run {run.run_id} ({run.name}): {run.status}, {summary['generations']} "
             f"generation(s)"]
    if summary["best_fitness"]:
        lines[0] += f", best fitness {summary['best_fitness'][-1]:.4f}"
    if summary.get("validation_success_rate") is not None:
        lines[0] += f", validation success {summary['validation_success_rate']:.0%}"
    if run.engine_state is not None:
        engine = method_of(ExperimentConfig.model_validate(run.experiment))
        best, _ = engine.best(engine.loads(run.engine_state))
        best = engine.simplified(best)  # a tree without introns, as the thesis shows it
        lines.append(engine.describe(best))
    return "\n".join(lines)


def _progress(coordinator: Any, stop: threading.Event) -> None:
    """Print the runs' events (stderr) as they happen: `RunLog`'s lines."""
    from plumeforge.cli._runlog import RunLog

    log = RunLog(coordinator.store, lambda line: typer.echo(f"  {line}", err=True))
    events = coordinator.subscribe()
    try:
        while not stop.is_set():
            try:
                kind, data = events.get(timeout=0.5)
            except Exception:  # queue.Empty
                continue
            log.event(kind, data)
    finally:
        coordinator.unsubscribe(events)


def _api_settings(host: str | None, port: int | None, config_dirs: list[Path] | None,
                  allowed_hosts: list[str] | None) -> Any:
    """The API's Settings: the options given, else the PLUMEFORGE_* env vars; a bad value
    is a usage error naming the option."""
    from pydantic import ValidationError

    from services.api import Settings

    hosts = [h.strip() for value in allowed_hosts or [] for h in value.split(",") if h.strip()]
    given = {k: v for k, v in {"host": host, "port": port, "config_dirs": config_dirs or None,
                               "allowed_hosts": hosts or None}.items() if v is not None}
    try:
        return Settings(**given)  # type: ignore[arg-type]
    except ValidationError as err:
        options = {"config_dirs": "--config-dir", "allowed_hosts": "--allowed-hosts",
                   "host": "--host", "port": "--port"}
        first = err.errors()[0]
        field = str(first["loc"][0]) if first["loc"] else ""
        raise typer.BadParameter(first["msg"].removeprefix("Value error, "),
                                 param_hint=options.get(field, field)) from None


def _start_api(coordinator: Any, campaigns: Any, own: Any, settings: Any, port: int | None,
               log_level: str) -> Any:
    """Serve the REST API: from its own process when `own` (an ApiProcess), else from a
    thread of this one. An explicit --port/$PLUMEFORGE_PORT that cannot be bound is an
    error; the default port in use only costs a warning (the runs go on)."""
    from services.api import ApiServer, create_app

    level = "warning" if log_level.upper() != "DEBUG" else "debug"
    server = own or ApiServer(create_app(settings, coordinator, campaigns), settings.host,
                              settings.port, level)
    try:
        if own is not None:
            bound = own.listening()
        else:
            server.start()
            bound = server.port
    except RuntimeError as err:
        if own is not None:
            own.stop()
        if port is not None or "PLUMEFORGE_PORT" in os.environ:
            coordinator.close()
            raise typer.BadParameter(str(err), param_hint="--port") from None
        typer.echo(f"warning: {err}; serving no API (use --port)", err=True)
        return None
    shown = "127.0.0.1" if settings.host in ("0.0.0.0", "::") else settings.host
    base = f"http://{shown}:{bound}"
    typer.echo(f"Dashboard on {base}/  (API docs on {base}/docs"
               f"{', token required for changes' if settings.api_token else ''})", err=True)
    return server


def _shown(db: str) -> str:
    """A --db value fit for a log: a URL's password masked."""
    if "://" not in db:
        return db
    from sqlalchemy.engine import make_url

    return make_url(db).render_as_string(hide_password=True)


def register(app: typer.Typer, bench: typer.Typer) -> None:
    @app.command()
    def up(
        workers: Annotated[int, typer.Option("--workers", min=0, max=1024,
                                             help="local worker processes (default: cores)")]
        = os.cpu_count() or 1,
        db: Annotated[str, typer.Option("--db", help="SQLite file or SQLAlchemy URL")]
        = "plumeforge.db",
        zenoh_endpoint: Annotated[str, typer.Option("--zenoh", help="embedded router listens here")]
        = "tcp/127.0.0.1:7447",
        router: Annotated[str | None, typer.Option("--router",
                                                   help="use this router instead of embedding")]
        = None,
        submit: Annotated[list[str] | None, typer.Option(
            "--submit", help="an experiment to start: a bundled name (`plumeforge experiments` "
            "lists them) or a YAML file; repeatable")]
        = None,
        exit_when_done: Annotated[bool, typer.Option(
            "--exit-when-done", help="stop when no run is left; exit 1 if a run it resumed or "
            "submitted failed")] = False,
        as_json: Annotated[bool, typer.Option("--json", help="print each run's summary")]
        = False,
        prefix: Annotated[str, typer.Option("--prefix", help="key prefix of the deployment "
                                            "(its workers give the same)")] = "plumeforge",
        log_level: Annotated[LogLevel, typer.Option("--log-level", case_sensitive=False,
                                                    help=LOG_LEVEL_HELP)] = "WARNING",
        zenoh_config: Annotated[str | None, typer.Option(
            "--zenoh-config", envvar="PLUMEFORGE_ZENOH_CONFIG",
            help="Zenoh JSON5 file merged under the session (auth, TLS); the local workers "
                 "get it too")] = None,
        host: Annotated[str | None, typer.Option(
            "--host", help="API bind address", show_default="$PLUMEFORGE_HOST or 127.0.0.1")]
        = None,
        port: Annotated[int | None, typer.Option(
            "--port", min=0, max=65535, help="API port",
            show_default="$PLUMEFORGE_PORT or 8000")] = None,
        no_api: Annotated[bool, typer.Option("--no-api", help="do not serve the REST API")]
        = False,
        config_dir: Annotated[list[Path] | None, typer.Option(
            "--config-dir", help="a directory whose files a submitted experiment or campaign "
            "may name (by name, never by path; besides the bundled configs); repeatable",
            show_default="$PLUMEFORGE_CONFIG_DIRS or none")] = None,
        allowed_hosts: Annotated[list[str] | None, typer.Option(
            "--allowed-hosts", help="host names the API answers for (the Host header; "
            "comma-separated or repeated; '*' any)",
            show_default="$PLUMEFORGE_ALLOWED_HOSTS, else the --host address (with "
            "localhost when loopback; any for 0.0.0.0)")] = None,
        max_attempts: Annotated[int, typer.Option(
            "--max-attempts", min=1, max=1000,
            help="attempts a job gets (errors, lost workers, expired leases) before its "
                 "run fails")] = 5,
        verify_fraction: Annotated[float, typer.Option(
            "--verify-fraction", min=0.0, max=1.0,
            help="share of results the coordinator evaluates again to check the workers "
                 "(docs/service.md, Verified results)")] = 0.02,
        verify_new_best: Annotated[bool, typer.Option(
            "--verify-new-best/--no-verify-new-best",
            help="evaluate again every result that would be a run's new best")] = True,
        verify_probation: Annotated[int, typer.Option(
            "--verify-probation", min=0, max=1_000_000,
            help="a worker's first results, every one evaluated again")] = 20,
        verify_seed: Annotated[int | None, typer.Option(
            "--verify-seed", min=0, max=2**63 - 1,
            help="key of the sampling of checked results, for a reproducible audit or test "
                 "(anyone who knows it can tell which results are checked)",
            show_default="a secret drawn at start")] = None,
        worker_grace: Annotated[float, typer.Option(
            "--worker-grace", min=0.0, max=3600.0,
            help="seconds an unreachable worker keeps its jobs before it counts as gone (a "
                 "busy machine's link lease can run out)")] = 10.0,
        nice: Annotated[int, typer.Option(
            "--nice", min=0, max=19, envvar="PLUMEFORGE_NICE",
            help="niceness added to the coordinator and the local workers (not to the API's "
                 "process), which then run as batch work: on a busy machine the dashboard "
                 "and API answer first; 0: neither")] = 5,
    ) -> None:
        """The service: coordinator, in-process Zenoh router, local workers and REST API, on
        a SQLite file (`submit`, `campaign submit` and the dashboard send it work).

        The dashboard and API are served on http://127.0.0.1:8000 (API docs at /docs)
        unless --no-api."""
        from common.config import ConfigError, load_experiment
        from common.wire import Keys
        from plumeforge.api_process import ApiProcess
        from services.campaigns import CAMPAIGN_CALLS, CampaignManager
        from services.coordinator import (
            COORDINATOR_CALLS,
            STATUS_BEFORE,
            STORE_WRITES,
            Coordinator,
            RpcAddress,
            RpcServer,
            VerifyPolicy,
            ZenohTransport,
        )
        from services.store import open_store
        from workers import lower_priority, start_worker_processes

        logging.basicConfig(level=log_level,
                            format="%(asctime)s %(name)s %(levelname)s %(message)s")
        try:
            experiments = [load_experiment(s) for s in submit or []]
        except ConfigError as err:
            raise typer.BadParameter(str(err), param_hint="--submit") from None
        api_settings = _api_settings(host, port, config_dir, allowed_hosts)
        settings = None if no_api else api_settings
        # the API in a process of its own (plumeforge/api_process.py), started again if it
        # dies; a memory store cannot be shared, so its API stays in this process
        rpc, own = None, None
        if settings is not None and db != "memory":
            rpc = RpcAddress()
            own = ApiProcess(db, rpc, settings, "debug" if log_level == "DEBUG" else "warning")
        # from here on (every thread of this process, the local workers) the evolution is
        # batch work, below the API's process: a busy machine answers requests first
        lower_priority(nice)
        try:
            store = open_store(db)
            transport = ZenohTransport(Keys(prefix), listen=None if router else zenoh_endpoint,
                                       connect=router, config_file=zenoh_config)
        except BaseException:
            if own is not None:
                own.stop()
                rpc.remove()  # type: ignore[union-attr]
            raise
        coordinator = Coordinator(store, transport, max_attempts=max_attempts,
                                  verify=VerifyPolicy(verify_fraction, verify_new_best,
                                                      verify_probation, verify_seed),
                                  grace_s=worker_grace)
        run_ids = coordinator.start()
        run_ids += [coordinator.submit(exp) for exp in experiments]
        # the campaigns came over the API: their names are found as the API finds them
        campaigns = CampaignManager(coordinator, api_settings.campaign_concurrency,
                                    configs=api_settings.configs)
        campaigns.start()  # every campaign left running goes on
        server = None if rpc is None else RpcServer(
            rpc, {"coordinator": (coordinator, COORDINATOR_CALLS),
                  "campaigns": (campaigns, CAMPAIGN_CALLS), "store": (store, STORE_WRITES)},
            coordinator.subscribe, coordinator.unsubscribe, status=coordinator.status,
            status_before=STATUS_BEFORE)
        endpoint = router or zenoh_endpoint
        api = None if settings is None else _start_api(coordinator, campaigns, own, settings,
                                                       port, log_level)
        procs = (start_worker_processes(endpoint, workers, prefix, log_level, zenoh_config,
                                        batch=nice > 0) if workers else [])
        typer.echo(f"coordinator on {endpoint}, store {_shown(db)}, {workers} local worker(s); "
                   f"runs: {', '.join(run_ids) or 'none'} (the first start compiles the numba "
                   f"kernels: about a minute)", err=True)
        done, statuses = threading.Event(), []
        threading.Thread(target=_progress, args=(coordinator, done), daemon=True).start()
        signal.signal(signal.SIGTERM, lambda *a: done.set())
        signal.signal(signal.SIGINT, lambda *a: done.set())
        failure = None
        try:
            while not done.wait(0.5):
                if exit_when_done and not coordinator.busy() and not campaigns.busy():
                    break
                if api is own is not None and (failure := own.check()) is not None:
                    typer.echo(f"error: {failure}; stopping (the runs stay resumable)",
                               err=True)
                    break
        finally:
            for p in procs:
                if p.is_alive() and p.pid is not None:
                    os.kill(p.pid, signal.SIGTERM)
            for p in procs:
                p.join(timeout=30)
            for run_id in run_ids:
                summary = run_summary(store, run_id)
                statuses.append(summary["status"])
                if as_json:
                    typer.echo(json.dumps(summary))
                else:
                    typer.echo(describe_run(store, summary))
            if api is not None:
                api.stop()
            if server is not None:
                server.close()
            campaigns.close()
            coordinator.close()
        if failure is not None:  # no API to serve: an error, for whatever runs `up`
            raise typer.Exit(1)
        if exit_when_done and "failed" in statuses:  # a cancelled run was meant to stop
            typer.echo(f"{statuses.count('failed')} run(s) failed", err=True)
            raise typer.Exit(1)

    @bench.command("service")
    def bench_service_command(
        as_json: Annotated[bool, typer.Option("--json", help="end with one JSON line")] = False,
        experiment: Annotated[str, typer.Option(
            "--experiment", help="a bundled experiment (`plumeforge experiments` lists them) "
            "or a YAML file")]
        = "g1_stable_corner",
        generations: Annotated[int, typer.Option(
            "--generations", min=3, help="generations per run (generation 0 is not timed)")] = 8,
        rounds: Annotated[int, typer.Option(
            "--rounds", min=1, help="paired rounds: one local and one service run each")] = 40,
    ) -> None:
        """Service overhead vs in-process evaluation, and the pull queue's dispatch capacity."""
        from plumeforge.cli._bench_service import bench_service

        result = bench_service(experiment, generations, rounds)
        print_figures(result, as_json)

    @app.command("router")
    def router_command(
        listen: Annotated[str, typer.Option("--listen", help="endpoint to listen on")]
        = "tcp/127.0.0.1:7447",
        config: Annotated[Path | None, typer.Option("--config",
                                                    help="Zenoh JSON5 config file")] = None,
    ) -> None:
        """A standalone Zenoh router (no zenohd needed), for multi-machine setups."""
        import zenoh

        from common.wire import router_config

        if config is not None:
            session = zenoh.open(zenoh.Config.from_file(str(config)))
            typer.echo(f"router started from {config}", err=True)
        else:
            session = zenoh.open(zenoh.Config.from_json5(router_config(listen)))
            typer.echo(f"router listening on {listen}", err=True)
        stop = threading.Event()
        signal.signal(signal.SIGTERM, lambda *a: stop.set())
        signal.signal(signal.SIGINT, lambda *a: stop.set())
        stop.wait()
        session.close()
