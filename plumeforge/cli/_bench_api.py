"""`plumeforge bench api`: the REST API under load, on SQLite or PostgreSQL.

It starts its own `plumeforge up` (loopback only, free ports, `workers` local worker
processes, the store `db`: a SQLite file in a temporary folder unless given, or a throwaway
PostgreSQL server with `postgres_temp`) and waits for its workers. Then, from one asyncio
process with httpx, for `seconds`:
- `sse` clients follow GET /api/events, connected before the first run is submitted;
- `runs` small runs (population `population`, default 20, 1 evaluation, 100,000
  generations: more than the window lasts) are submitted at once (POST /api/runs);
- `pollers` clients each loop over GET /api/runs, GET /api/runs/ID/generations?after=N for
  a random run (N: the last generation that poller has of it) and, every 5th round,
  GET /api/workers, then wait `poll_interval` seconds (the dashboard polls every 2 to 10 s).
  Each starts at a random point of its first interval, as independent browsers would;
  `in_phase` starts them all at once instead, so their requests come in bursts of
  `pollers` (each burst queues in the API: its last request waits for all the others).
At the end each run is cancelled, read back (its status and generations) and deleted, and
`up` is stopped: a given store is left as it was found.

Figures: `p50_ms`, `p95_ms`, `p99_ms` over every timed request (from sending it to its
whole body read), the same per endpoint (`per_endpoint`), `events` (SSE events received,
all clients), `events_lag_ms_p95` (receive time − the generation's `committed_at`, over
every generation event of every client), `events_missed` (events a client never got: the
gaps in each stream's ids; the hub drops them for a client more than 1000 behind) and
`errors`: non-2xx answers, failed requests (timeouts, refused connections) and event
streams that fail or end before the window closes. The load generator shares the machine
with `up`: its own CPU is `client_cpu_s`, `up`'s is `service_cpu_s` (its workers not
counted), and the load average is read at both ends.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import typer

from plumeforge.cli._output import print_figures

__all__ = ["bench_api", "register"]

RUN = {"name": "bench-api", "algorithm": "g1", "environment": "stable", "start": "corner",
       "fitness": "F2", "evaluations": 1, "population": 20, "generations": 100_000,
       "validation_instances": 1}
OVER = ("finished", "cancelled", "failed")
TIMEOUT_S = 30.0  # per request; an SSE stream is silent 15 s at most (its keep-alive)


class BenchError(RuntimeError):
    """The stack did not come up as asked (no API, workers missing): no figure is reported."""


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def backend_of(db: str) -> str:
    """`sqlite`, `postgresql`, … : what a `--db` value opens (`open_store`'s rules)."""
    if db == "memory":
        return "memory"
    return db.split("://")[0].split("+")[0] if "://" in db else "sqlite"


@contextlib.contextmanager
def temp_postgres() -> Iterator[str]:
    """plumeforge.postgres.temp_postgres, its failures as BenchError."""
    from plumeforge.postgres import PostgresError
    from plumeforge.postgres import temp_postgres as server

    try:
        with server() as url:
            yield url
    except PostgresError as err:
        raise BenchError(f"--postgres-temp: {err}; or give --db postgresql+psycopg://…"
                         ) from None


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """SIGTERM to `up`'s process group (it and its workers), SIGKILL after 60 s."""
    for sig, wait in ((signal.SIGTERM, 60), (signal.SIGKILL, 10)):
        if proc.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(wait)


def cpu_s(pid: int) -> float | None:
    """CPU seconds (user + system) process `pid` has used, its children not counted; None
    where there is no /proc."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def api_pid(pid: int) -> int | None:
    """The API's process of `up` `pid`: its child with the same command line (a forked
    copy; the workers are spawned, with a command line of their own), or None."""
    try:
        own = Path(f"/proc/{pid}/cmdline").read_bytes()
        children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        return None
    for child in map(int, children):
        with contextlib.suppress(OSError):
            if Path(f"/proc/{child}/cmdline").read_bytes() == own:
                return child
    return None


def _cpus(pids: list[int | None]) -> list[float | None]:
    return [None if p is None else cpu_s(p) for p in pids]


@contextlib.contextmanager
def service(db: str, workers: int, folder: Path, start_timeout_s: float = 300.0
            ) -> Iterator[tuple[str, int]]:
    """`plumeforge up` on loopback and free ports; yields its base URL and pid once the API
    answers and `workers` worker processes are live (BenchError after `start_timeout_s`)."""
    import httpx

    port = _port()
    err = folder / "up.err"
    with open(folder / "up.out", "wb") as out, open(err, "wb") as errors:
        proc = subprocess.Popen(
            [sys.executable, "-m", "plumeforge", "up", "--workers", str(workers), "--db", db,
             "--zenoh", f"tcp/127.0.0.1:{_port()}", "--host", "127.0.0.1", "--port", str(port),
             "--log-level", "WARNING"],
            stdout=out, stderr=errors, stdin=subprocess.DEVNULL, start_new_session=True)
        url = f"http://127.0.0.1:{port}"
        try:
            end, live = time.monotonic() + start_timeout_s, -1
            while live < workers:
                if proc.poll() is not None:
                    raise BenchError(f"up exited ({proc.returncode}):\n{err.read_text()[-3000:]}")
                if time.monotonic() > end:
                    raise BenchError(f"after {start_timeout_s:g} s: " + (
                        "the API never answered" if live < 0 else
                        f"{live} of {workers} worker processes live"))
                with contextlib.suppress(httpx.HTTPError, ValueError, KeyError):
                    live = httpx.get(f"{url}/api/workers?live=true",
                                     timeout=5).json()["live_processes"]
                time.sleep(0.25)
            yield url, proc.pid
        finally:
            _stop(proc)


@dataclass
class _Stats:
    ms: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    errors: Counter[str] = field(default_factory=Counter)
    events: int = 0
    missed: int = 0  # events a client never got: gaps in the stream's ids
    lag_ms: list[float] = field(default_factory=list)

    def fail(self, what: str) -> None:
        self.errors[what] += 1


async def _timed(client: Any, stats: _Stats, name: str, method: str, url: str,
                 **kw: Any) -> Any:
    """The response (None if it failed or is not 2xx), its time filed under `name`."""
    import httpx

    t0 = time.perf_counter()
    try:
        r = await client.request(method, url, **kw)
    except httpx.HTTPError as err:
        stats.fail(f"{name}: {type(err).__name__}")
        return None
    stats.ms[name].append((time.perf_counter() - t0) * 1000)
    if not r.is_success:
        stats.fail(f"{name}: {r.status_code}")
        return None
    return r


async def _follow(client: Any, stats: _Stats, connected: list[int],
                  closing: asyncio.Event) -> None:
    """One SSE client until cancelled: counts the events and the generations' lag."""
    try:
        async with client.stream("GET", "/api/events") as r:
            if r.status_code != 200:
                stats.fail(f"SSE: {r.status_code}")
                return
            kind, data, last = "", "", 0
            async for line in r.aiter_lines():
                if line.startswith("id: "):
                    event_id = int(line[4:])
                    stats.missed += max(0, event_id - last - 1) if last else 0
                    last = event_id
                elif line.startswith("event: "):
                    kind = line[7:]
                elif line.startswith("data: "):
                    data = line[6:]
                elif line == ": connected":
                    connected[0] += 1
                elif not line and kind:
                    stats.events += 1
                    if kind == "generation":
                        stats.lag_ms.append((time.time() - json.loads(data)["committed_at"])
                                            * 1000)
                    kind = ""
        if not closing.is_set():
            stats.fail("SSE: the stream ended")
    except Exception as err:  # each is counted (a cancel is no Exception)
        if not closing.is_set():
            stats.fail(f"SSE: {type(err).__name__}")


async def _poll(client: Any, stats: _Stats, run_ids: list[str], deadline: float,
                interval: float, rng: random.Random, in_phase: bool) -> None:
    """One dashboard-like client: the runs, a random run's new generations, the workers;
    it starts at a random point of its first interval unless `in_phase`."""
    after: dict[str, int] = {}
    rounds = 0
    if not in_phase:
        await asyncio.sleep(rng.uniform(0.0, interval))
    while time.monotonic() < deadline:
        await _timed(client, stats, "GET /api/runs", "GET", "/api/runs")
        if run_ids:
            run_id = rng.choice(run_ids)
            r = await _timed(client, stats, "GET /api/runs/{id}/generations", "GET",
                             f"/api/runs/{run_id}/generations",
                             params={"after": after.get(run_id, -1)})
            if r is not None and (rows := r.json()):
                after[run_id] = rows[-1]["generation"]
        if rounds % 5 == 0:
            await _timed(client, stats, "GET /api/workers", "GET", "/api/workers")
        rounds += 1
        await asyncio.sleep(max(0.0, min(interval, deadline - time.monotonic())))


async def _load(url: str, pid: int, seconds: float, runs: int, population: int, sse: int,
                pollers: int, poll_interval: float, seed: int, in_phase: bool
                ) -> dict[str, Any]:
    """Every simulated client has its own connection (its own httpx client), as a browser
    would; the runs are submitted, and cleaned up, through one more."""
    import multiprocessing

    import httpx

    stats = _Stats()
    # The event-stream clients run in a process of their own: 50 browsers do not share
    # one event loop with the pollers, and parsing ~3,000 events a second in the pollers'
    # loop would add its delay to every timed request.
    ctx = multiprocessing.get_context("spawn")
    conn, child = ctx.Pipe()
    followers = ctx.Process(target=_sse_main, args=(url, sse, child), name="bench-sse")
    followers.start()
    child.close()
    try:
        if not conn.poll(TIMEOUT_S + 30):
            raise BenchError("the event-stream clients did not start")
        _, connected = conn.recv()
        if connected < sse:
            stats.fail(f"SSE: {sse - connected} stream(s) not connected")
        async with contextlib.AsyncExitStack() as clients:
            def client(connections: int = 1) -> Any:
                return clients.enter_async_context(httpx.AsyncClient(
                    base_url=url, timeout=httpx.Timeout(TIMEOUT_S),
                    limits=httpx.Limits(max_connections=connections)))

            submitter = await client(runs)
            polling = [await client() for _ in range(pollers)]
            pids = [pid, api_pid(pid), followers.pid]
            cpu0, cpus0, load0 = time.process_time(), _cpus(pids), os.getloadavg()[0]
            t0 = time.monotonic()
            deadline = t0 + seconds
            answers = await asyncio.gather(*(
                _timed(submitter, stats, "POST /api/runs", "POST", "/api/runs",
                       json={**RUN, "population": population, "seed": k})
                for k in range(runs)))
            run_ids = [r.json()["run_id"] for r in answers if r is not None]
            rng = random.Random(seed)
            await asyncio.gather(*(_poll(c, stats, run_ids, deadline, poll_interval,
                                         random.Random(rng.random()), in_phase)
                                   for c in polling))
            await asyncio.sleep(max(0.0, deadline - time.monotonic()))
            elapsed = time.monotonic() - t0
            cpu, cpus1, load1 = time.process_time() - cpu0, _cpus(pids), os.getloadavg()[0]
            conn.send("close")
            if not conn.poll(TIMEOUT_S):
                raise BenchError("the event-stream clients did not report")
            _, streamed = conn.recv()
            stats.events, stats.missed = streamed["events"], streamed["missed"]
            stats.lag_ms = streamed["lag_ms"]
            stats.errors.update(streamed["errors"])
            ends = await _clean_up(submitter, run_ids)
    finally:
        followers.join(10)
        if followers.is_alive():
            followers.kill()
        conn.close()
    used = [None if a is None or b is None else round(b - a, 1)
            for a, b in zip(cpus0, cpus1, strict=True)]
    cpu += used[2] or 0.0
    figures = _figures(stats, elapsed, run_ids, ends, cpu, (load0, load1))
    figures["service_cpu_s"], figures["api_cpu_s"] = used[0], used[1]
    return figures


def _sse_main(url: str, sse: int, conn: Any) -> None:
    """The event-stream clients' process: report how many connected, follow until told to
    close, then report what they got."""
    asyncio.run(_sse(url, sse, conn))


async def _sse(url: str, sse: int, conn: Any) -> None:
    import httpx

    stats, connected, closing = _Stats(), [0], asyncio.Event()
    async with contextlib.AsyncExitStack() as clients:
        streams = [asyncio.create_task(_follow(
            await clients.enter_async_context(httpx.AsyncClient(
                base_url=url, timeout=httpx.Timeout(TIMEOUT_S))), stats, connected, closing))
            for _ in range(sse)]
        end = time.monotonic() + TIMEOUT_S
        while connected[0] < sse and time.monotonic() < end and not all(
                s.done() for s in streams):
            await asyncio.sleep(0.05)
        conn.send(("connected", connected[0]))
        while not conn.poll():
            await asyncio.sleep(0.05)
        conn.recv()
        closing.set()
        for s in streams:
            s.cancel()
        await asyncio.gather(*streams, return_exceptions=True)
    conn.send(("stats", {"events": stats.events, "missed": stats.missed,
                         "lag_ms": stats.lag_ms, "errors": dict(stats.errors)}))


async def _clean_up(client: Any, run_ids: list[str]) -> list[dict[str, Any]]:
    """Cancel every run, wait for it to be over, keep its last state, delete it."""
    for run_id in run_ids:
        r = await client.post(f"/api/runs/{run_id}/cancel")
        if r.status_code not in (200, 409):  # 409: it was over already
            raise BenchError(f"cancelling run {run_id}: {r.status_code} {r.text}")
    ends = []
    for run_id in run_ids:
        end = time.monotonic() + 60
        while (run := (await client.get(f"/api/runs/{run_id}")).json())["status"] not in OVER:
            if time.monotonic() > end:
                raise BenchError(f"run {run_id} still {run['status']} 60 s after its cancel")
            await asyncio.sleep(0.1)
        ends.append(run)
        r = await client.delete(f"/api/runs/{run_id}")
        if r.status_code != 204:
            raise BenchError(f"deleting run {run_id}: {r.status_code} {r.text}")
    return ends


def _ms(values: list[float], q: float) -> float | None:
    import numpy as np

    return round(float(np.percentile(values, q)), 1) if values else None


def _figures(stats: _Stats, elapsed: float, run_ids: list[str], ends: list[dict[str, Any]],
             cpu: float, load: tuple[float, float]) -> dict[str, Any]:
    every = [t for ts in stats.ms.values() for t in ts]
    failed: Counter[str] = Counter()
    for what, n in stats.errors.items():
        failed[what.split(": ")[0]] += n
    per_endpoint = {name: {"requests": len(ts), "errors": failed[name], "p50_ms": _ms(ts, 50),
                           "p95_ms": _ms(ts, 95), "max_ms": round(max(ts), 1)}
                    for name, ts in sorted(stats.ms.items())}
    return {"seconds": round(elapsed, 1), "requests": len(every),
            "requests_per_s": round(len(every) / elapsed, 1),
            "errors": sum(stats.errors.values()), "p50_ms": _ms(every, 50),
            "p95_ms": _ms(every, 95), "p99_ms": _ms(every, 99), "events": stats.events,
            "events_missed": stats.missed,
            "generation_events": len(stats.lag_ms), "events_lag_ms_p50": _ms(stats.lag_ms, 50),
            "events_lag_ms_p95": _ms(stats.lag_ms, 95), "runs": len(run_ids),
            "runs_cancelled": sum(r["status"] == "cancelled" for r in ends),
            "generations_committed": sum(r["generations_done"] for r in ends),
            "client_cpu_s": round(cpu, 1), "load_avg_1m": [round(x, 2) for x in load],
            "per_endpoint": per_endpoint, "error_kinds": dict(stats.errors)}


def bench_api(seconds: float = 60.0, runs: int = 20, sse: int = 50, pollers: int = 20,
              workers: int = 2, db: str | None = None, postgres_temp: bool = False,
              poll_interval: float = 0.5, population: int = 20, seed: int = 0,
              in_phase: bool = False) -> dict[str, Any]:
    """The figures above, as a dict (BenchError, and none, if `up` does not come up)."""
    with contextlib.ExitStack() as stack:
        folder = Path(stack.enter_context(tempfile.TemporaryDirectory(
            prefix="plumeforge-bench-api-")))
        if postgres_temp:
            db = stack.enter_context(temp_postgres())
        db = db or str(folder / "bench.db")
        url, pid = stack.enter_context(service(db, workers, folder))
        figures = asyncio.run(_load(url, pid, seconds, runs, population, sse, pollers,
                                    poll_interval, seed, in_phase))
    return {"backend": backend_of(db), "workers": workers, "population": population,
            "sse_clients": sse, "pollers": pollers, "poll_interval_s": poll_interval,
            "pollers_in_phase": in_phase, **figures}


def bench_api_command(
    as_json: Annotated[bool, typer.Option("--json", help="end with one JSON line")] = False,
    seconds: Annotated[float, typer.Option("--seconds", min=1.0, max=3600.0,
                                           help="how long the load lasts")] = 60.0,
    runs: Annotated[int, typer.Option("--runs", min=1, max=200,
                                      help="small runs submitted at the start")] = 20,
    population: Annotated[int, typer.Option("--population", min=10, max=1000,
                                            help="population of each run")] = 20,
    sse: Annotated[int, typer.Option("--sse", min=0, max=500,
                                     help="clients following GET /api/events")] = 50,
    pollers: Annotated[int, typer.Option(
        "--pollers", min=0, max=200,
        help="clients polling GET /api/runs and a run's generations")] = 20,
    poll_interval: Annotated[float, typer.Option(
        "--poll-interval", min=0.0, max=60.0,
        help="seconds a poller waits between its rounds (0: none)")] = 0.5,
    in_phase: Annotated[bool, typer.Option(
        "--in-phase", help="start every poller at once, so that their requests come in "
        "bursts (by default each starts at a random point of its first interval)")] = False,
    workers: Annotated[int, typer.Option("--workers", min=1, max=64,
                                         help="local worker processes of the service")] = 2,
    db: Annotated[str | None, typer.Option(
        "--db", help="the service's store: a SQLite file or a SQLAlchemy URL, e.g. "
        "postgresql+psycopg://user@host/db (its bench runs are deleted at the end)",
        show_default="a SQLite file in a temporary folder")] = None,
    postgres_temp: Annotated[bool, typer.Option(
        "--postgres-temp", help="start a throwaway PostgreSQL server (Debian's package) "
        "for the store")] = False,
) -> None:
    """The REST API under load: runs, SSE clients and pollers on a `plumeforge up` of its own
    (loopback); request latency, errors and event lag (plumeforge/cli/_bench_api.py)."""
    if db is not None and postgres_temp:
        raise typer.BadParameter("give --db or --postgres-temp, not both",
                                 param_hint="--postgres-temp")
    try:
        result = bench_api(seconds, runs, sse, pollers, workers, db, postgres_temp,
                           poll_interval, population, in_phase=in_phase)
    except BenchError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(1) from None
    print_figures(result, as_json)


def register(app: typer.Typer, bench: typer.Typer) -> None:
    """Add `bench api` to the CLI."""
    bench.command("api")(bench_api_command)
