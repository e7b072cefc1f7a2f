"""`plumeforge up` serves its API from a process of its own (plumeforge/api_process.py):
which process holds the port, the priorities, that the process never outlives `up`, and
that `up` starts it again when it dies (or exits non-zero when it cannot)."""

from __future__ import annotations

import os
import signal
import socket
import sqlite3
import subprocess
import time
from pathlib import Path

import httpx
import pytest

from tests.api.stack import api_process as _api_process
from tests.api.stack import experiment, running_stack
from tests.services.procs import PLUMEFORGE, free_port, stop


def _children(pid: int) -> list[int]:
    return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]


def _cmdline(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def _workers(up: int) -> list[int]:
    return [c for c in _children(up) if b"spawn_main" in _cmdline(c)]


def _listening_inodes(port: int) -> set[str]:
    """Socket inodes listening on 127.0.0.1:`port` (state 0A in /proc/net/tcp)."""
    out = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        fields = line.split()
        if fields[1].endswith(f":{port:04X}") and fields[3] == "0A":
            out.add(fields[9])
    return out


def _sockets(pid: int) -> set[str]:
    out = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            out.add(target[8:-1])
    return out


def _nice(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[16])


def _gone(pid: int, timeout_s: float = 20.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            return True
        if state == "Z":  # exited, not yet reaped by its (dead) parent's reaper
            return True
        time.sleep(0.05)
    return False


def test_the_api_has_a_process_of_its_own_at_normal_priority(tmp_path: Path) -> None:
    # the default niceness (the suite runs its stacks at PLUMEFORGE_NICE=0: tests/conftest)
    with running_stack(tmp_path, env={"PLUMEFORGE_NICE": "5"}) as stack, \
            stack.client() as client:
        up = stack.proc.pid
        api = _api_process(up)
        assert api is not None, "no API process under up"
        listening = _listening_inodes(stack.port)
        assert listening, "nothing listens on the API's port"
        assert listening <= _sockets(api)  # the API's process holds the port ...
        assert not listening & _sockets(up)  # ... and the coordinator's does not
        # the evolution is batch work below it: the coordinator and its local workers
        assert _nice(api) == 0 and _nice(up) == 5
        assert os.sched_getscheduler(api) == os.SCHED_OTHER
        assert os.sched_getscheduler(up) == os.SCHED_BATCH
        workers = _workers(up)
        assert workers and all(_nice(w) == 5 for w in workers)
        assert all(os.sched_getscheduler(w) == os.SCHED_BATCH for w in workers)
        # `plumeforge worker` on a spare machine: --nice N (env PLUMEFORGE_NICE) and batch
        for nice, policy in ((7, os.SCHED_BATCH), (0, os.SCHED_OTHER)):
            extra = subprocess.Popen(
                [*PLUMEFORGE, "worker", "--connect", stack.zenoh, "--processes", "1"],
                env={**os.environ, "PLUMEFORGE_NICE": str(nice)},
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
            try:
                end = time.monotonic() + 60
                while not _children(extra.pid):
                    assert time.monotonic() < end, "no worker process started"
                    time.sleep(0.05)
                spawned = _children(extra.pid)
                assert _nice(extra.pid) == nice and all(_nice(c) == nice for c in spawned)
                assert all(os.sched_getscheduler(c) == policy for c in spawned), nice
            finally:
                stop(extra)
        # the API's process submits through the coordinator and reads the store itself
        run = client.post("/api/runs", json=experiment(generations=2)).json()
        end = time.monotonic() + 120
        while (got := client.get(f"/api/runs/{run['run_id']}").json())["status"] != "finished":
            assert time.monotonic() < end, got
            time.sleep(0.2)
        gens = client.get(f"/api/runs/{run['run_id']}/generations").json()
        assert [g["generation"] for g in gens] == [0, 1]
        assert client.get("/api/workers?live=true").json()["live_processes"] == 1
        # generation 0 evaluates all 30 (later ones their offspring); the coordinator saves
        # its workers' counts every 2 s
        end = time.monotonic() + 30
        while sum(w["evaluations"] for w in client.get("/api/workers").json()["workers"]
                  ) < 30:
            assert time.monotonic() < end
            time.sleep(0.2)


def test_kill_9_of_up_ends_its_api_process(tmp_path: Path) -> None:
    with running_stack(tmp_path) as stack:
        api = _api_process(stack.proc.pid)
        assert api is not None
        os.kill(stack.proc.pid, signal.SIGKILL)
        stack.proc.wait(10)
        assert _gone(api), "the API's process outlived up"
        end = time.monotonic() + 20  # its last thread closes the port (the first may show
        while _listening_inodes(stack.port):  # as a zombie a moment before)
            assert time.monotonic() < end, "the API's port is still held"
            time.sleep(0.05)
        with socket.socket() as s:  # and the port is free for the next up
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind(("127.0.0.1", stack.port))


def _group_gone(pgid: int, timeout_s: float = 10.0) -> bool:
    """Whether every process of group `pgid` ends within `timeout_s` (multiprocessing's fork
    server and resource tracker end when their pipe from `up` reads end-of-file, a moment
    after `up`)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def _healthy(url: str) -> bool:
    try:
        return httpx.get(f"{url}/api/health", timeout=1).status_code == 200
    except httpx.HTTPError:
        return False


def _wait_generations(client: httpx.Client, run_id: str, at_least: int) -> None:
    end = time.monotonic() + 300  # the worker compiles its kernels first
    while client.get(f"/api/runs/{run_id}").json()["generations_done"] < at_least:
        assert time.monotonic() < end, client.get(f"/api/runs/{run_id}").json()
        time.sleep(0.2)


def test_a_killed_api_process_is_started_again_and_the_run_goes_on(tmp_path: Path) -> None:
    """kill -9 of the API's process mid-run: within 10 s another serves on the same port,
    with its own channel to the coordinator (a write, the pushed status); the run, which
    the coordinator's process drives, finishes every generation; up's log says so."""
    with running_stack(tmp_path) as stack:
        with stack.client() as client:
            run_id = client.post("/api/runs", json=experiment(generations=25)).json()["run_id"]
            _wait_generations(client, run_id, 1)
        api = _api_process(stack.proc.pid)
        assert api is not None
        os.kill(api, signal.SIGKILL)
        killed = time.monotonic()
        assert _gone(api)
        while not _healthy(stack.url):
            assert time.monotonic() - killed < 10, stack.stderr()
            time.sleep(0.05)
        back = _api_process(stack.proc.pid)
        assert back is not None and back != api
        assert _listening_inodes(stack.port) <= _sockets(back)
        with stack.client() as client:
            patched = client.patch(f"/api/runs/{run_id}", json={"tags": ["survived"]})
            assert patched.status_code == 200, patched.text
            assert client.get("/api/workers").json()["live_processes"] == 1
            end = time.monotonic() + 300
            while (run := client.get(f"/api/runs/{run_id}").json())["status"] != "finished":
                assert time.monotonic() < end, run
                time.sleep(0.2)
            gens = client.get(f"/api/runs/{run_id}/generations").json()
        assert [g["generation"] for g in gens] == list(range(25))
        assert run["tags"] == ["survived"]
        log = " ".join(stack.log.with_suffix(".err").read_text().split())
    assert f"the API's process (pid {api}) died (killed by SIGKILL)" in log
    assert f"the API's process is back: pid {back} serving on 127.0.0.1:{stack.port}" in log


def test_up_exits_non_zero_when_its_api_process_cannot_be_started_again(
        tmp_path: Path) -> None:
    """The API's process killed and its port taken by another program at once: each new
    process fails to bind; after 5 failures in a row (4 starts, back-off 0.5 s doubling)
    `up` says why and exits 1, its run stopped as at a shutdown (still `running`, for the
    next `up` to resume), nothing of it left running."""
    with running_stack(tmp_path) as stack:
        with stack.client() as client:
            # long enough to be going when up gives up, 10 to 15 s after the kill
            run_id = client.post("/api/runs", json=experiment(
                population=60, evaluations=3, generations=2000)).json()["run_id"]
            _wait_generations(client, run_id, 1)
        api = _api_process(stack.proc.pid)
        assert api is not None
        with socket.socket() as taken:
            taken.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            os.kill(api, signal.SIGKILL)
            end = time.monotonic() + 10
            while True:  # as soon as the dead process's socket is closed
                try:
                    taken.bind(("127.0.0.1", stack.port))
                    break
                except OSError:
                    assert time.monotonic() < end, "the killed API's port was never freed"
                    time.sleep(0.005)
            taken.listen()
            code = stack.proc.wait(120)
        log = " ".join(stack.log.with_suffix(".err").read_text().split())
    assert code == 1, log[-3000:]
    assert log.count("starting another") == 4, log[-3000:]
    assert ("error: the API's process cannot be started again: 5 failures in a row, the "
            "last: the new API process did not serve") in log
    assert "stopping (the runs stay resumable)" in log
    with sqlite3.connect(f"file:{stack.db}?mode=ro", uri=True) as con:
        ((status, done),) = con.execute("SELECT status, generations_done FROM runs "
                                        "WHERE run_id = ?", (run_id,)).fetchall()
    assert status == "running" and 1 <= done < 2000
    assert _group_gone(stack.proc.pid), "a process of up outlived it"


def test_a_memory_store_keeps_the_api_in_up(tmp_path: Path) -> None:
    """A memory store cannot be read from another process: the API stays in up's."""
    with running_stack(tmp_path, db="memory") as stack, stack.client() as client:
        assert _api_process(stack.proc.pid) is None
        assert _listening_inodes(stack.port) <= _sockets(stack.proc.pid)
        assert client.get("/api/runs").json()["total"] == 0


def test_an_explicit_port_in_use_is_an_error_and_leaves_nothing_running(
        tmp_path: Path) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        proc = subprocess.Popen(
            [*PLUMEFORGE, "up", "--workers", "0", "--db", str(tmp_path / "x.db"),
             "--zenoh", f"tcp/127.0.0.1:{free_port()}", "--port", str(port)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
        try:
            _, err = proc.communicate(timeout=120)
        finally:
            stop(proc)
    assert proc.returncode == 2, err.decode()
    text = " ".join(err.decode().split())
    assert "--port" in text and str(port) in text
    assert _group_gone(proc.pid)  # its fork server went with it


def test_the_api_process_writes_through_the_coordinators_store() -> None:
    """remote_store: reads from the store it wraps, writes sent to the server's store (one
    process writes the database, whatever reads it)."""
    from services.coordinator import STORE_WRITES, RpcAddress, RpcClient, RpcServer
    from services.coordinator._remote import remote_store
    from services.store import MemoryStore, StoreError
    from tests.services import store_records as rec

    local, coordinators = MemoryStore(), MemoryStore()
    for s in (local, coordinators):
        s.create_run(rec.run("r1"))
    address = RpcAddress()
    server = RpcServer(address, {"store": (coordinators, STORE_WRITES)},
                       lambda n: __import__("queue").Queue(n), lambda q: None)
    try:
        store = remote_store(local, RpcClient(address))
        store.set_run_tags("r1", ["seen"])
        assert coordinators.get_run("r1").tags == ["seen"]  # written there ...
        assert store.get_run("r1").tags == [] == local.get_run("r1").tags  # ... read here
        with pytest.raises(StoreError, match="unknown run nope"):  # its errors, as raised
            store.set_run_tags("nope", ["x"])
        store.delete_run("r1")
        assert coordinators.list_runs() == [] and len(local.list_runs()) == 1
    finally:
        server.close()


def test_every_store_method_is_a_read_or_a_write_the_coordinator_does() -> None:
    """A Store method added later is classified, or this fails: a write left out of
    STORE_WRITES would run in the API's process, a second writer of the database."""
    from services.coordinator import STORE_WRITES
    from services.store import Store

    methods = set(Store.__abstractmethods__)
    reads = {m for m in methods if m.startswith(("get_", "list_")) or m == "campaign_of_run"}
    assert {"get_run", "list_runs", "list_validations"} <= reads
    assert methods - reads == STORE_WRITES
