"""The local RPC channel of `plumeforge up` (services/coordinator/_rpc.py) and the
RemoteCoordinator over it (_remote.py): real Unix sockets, real server threads, and a
client in a spawned process of its own."""

from __future__ import annotations

import copy
import multiprocessing
import os
import queue
import socket
import stat
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest

from common.config import ExperimentConfig, load_experiment
from services.coordinator import (
    COORDINATOR_CALLS,
    STATUS_BEFORE,
    Coordinator,
    CoordinatorError,
    RemoteCoordinator,
    RpcAddress,
    RpcClient,
    RpcError,
    RpcServer,
)
from services.coordinator._rpc import STATUS
from services.store import MemoryStore, RunRecord

Event = tuple[str, dict[str, Any]]


def wait_for(predicate: Callable[[], object], what: str, timeout_s: float = 10.0) -> None:
    """Until `predicate()` holds (a guard against a hang, not a measure of time)."""
    end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.005)


class Bus:
    """subscribe/unsubscribe/publish over a list of queues, as Coordinator has them."""

    def __init__(self) -> None:
        self.queues: list[queue.Queue[Event]] = []

    def subscribe(self, maxsize: int = 1000) -> queue.Queue[Event]:
        q: queue.Queue[Event] = queue.Queue(maxsize)
        self.queues.append(q)
        return q

    def unsubscribe(self, q: queue.Queue[Event]) -> None:
        if q in self.queues:
            self.queues.remove(q)

    def publish(self, kind: str, data: dict[str, Any]) -> None:
        for q in list(self.queues):
            q.put_nowait((kind, data))


class Box:
    """A target: what it was asked, and answers of every sort."""

    def __init__(self) -> None:
        self.calls: list[tuple[Any, ...]] = []
        self.entered = threading.Event()  # slow() has begun
        self.release = threading.Event()  # slow() may return

    def add(self, a: int, b: int = 0, *, scale: int = 1) -> dict[str, Any]:
        self.calls.append(("add", a, b, scale))
        return {"sum": (a + b) * scale, "args": [a, b]}

    def secret(self) -> str:  # not in BOX_CALLS
        self.calls.append(("secret",))
        return "leaked"

    def record(self, pid: int, note: str) -> int:
        self.calls.append(("record", pid, note))
        return len(self.calls)

    def finish(self, run_id: str) -> None:
        raise CoordinatorError(f"run {run_id} is finished")

    def lam(self) -> Callable[[], int]:
        self.calls.append(("lam",))
        return lambda: 1

    def lock(self) -> Any:
        return threading.Lock()

    def bad_error(self) -> None:
        err = RuntimeError("holds a lock")
        err.lock = threading.Lock()  # type: ignore[attr-defined]
        raise err

    def slow(self) -> str:
        self.entered.set()
        if not self.release.wait(10):
            return "never released"
        return "slow done"

    def fast(self) -> str:
        return "fast"


BOX_CALLS = frozenset({"add", "record", "finish", "lam", "lock", "bad_error", "slow", "fast"})


@pytest.fixture
def serve() -> Iterator[Callable[..., RpcServer]]:
    """Make RpcServers at fresh addresses; every one is closed at the end."""
    servers: list[RpcServer] = []

    def make(targets: dict[str, tuple[object, frozenset[str]]], bus: Bus | None = None,
             **kwargs: Any) -> RpcServer:
        bus = bus or Bus()
        server = RpcServer(RpcAddress(), targets, bus.subscribe, bus.unsubscribe, **kwargs)
        servers.append(server)
        return server

    yield make
    for server in servers:
        server.close()


class Reader:
    """Reads `client.events(kinds)` from a thread of its own into a queue."""

    def __init__(self, client: RpcClient, kinds: tuple[str, ...]) -> None:
        self.got: queue.Queue[Event] = queue.Queue()
        self.ended = threading.Event()
        self.thread = threading.Thread(target=self._run, args=(client.events(kinds),),
                                       daemon=True)
        self.thread.start()

    def _run(self, events: Iterator[Event]) -> None:
        for event in events:
            self.got.put(event)
        self.ended.set()

    def until(self, last: Callable[[Event], bool]) -> list[Event]:
        """Every message up to and including the first for which `last` holds."""
        out: list[Event] = []
        while not out or not last(out[-1]):
            out.append(self.got.get(timeout=10))
        return out


def _events_only(messages: list[Event]) -> list[Event]:
    return [m for m in messages if m[0] != STATUS]


# 1. calls ------------------------------------------------------------------------------

def test_allowed_call_returns_its_value_and_others_are_refused(
        serve: Callable[..., RpcServer]) -> None:
    box = Box()
    server = serve({"box": (box, BOX_CALLS)})
    client = RpcClient(server.address)

    assert client.call("box", "add", 2, 5, scale=3) == {"sum": 21, "args": [2, 5]}
    assert client.call("box", "add", 4) == {"sum": 4, "args": [4, 0]}
    with pytest.raises(RpcError, match=r"^box\.secret cannot be called$"):
        client.call("box", "secret")
    with pytest.raises(RpcError, match=r"^nobody\.add cannot be called$"):
        client.call("nobody", "add", 1)
    with pytest.raises(RpcError, match=r"^box\.__init__ cannot be called$"):
        client.call("box", "__init__")
    assert client.call("box", "add", 1, 1) == {"sum": 2, "args": [1, 1]}  # still served
    assert box.calls == [("add", 2, 5, 3), ("add", 4, 0, 1), ("add", 1, 1, 1)]


# 2. errors -----------------------------------------------------------------------------

def test_errors_reach_the_caller_and_unpicklable_answers_give_rpc_error(
        serve: Callable[..., RpcServer]) -> None:
    box = Box()
    server = serve({"box": (box, BOX_CALLS)})
    client = RpcClient(server.address)

    with pytest.raises(CoordinatorError, match=r"^run x is finished$") as caught:
        client.call("box", "finish", "x")
    assert type(caught.value) is CoordinatorError
    with pytest.raises(RpcError, match=r"^box\.lam: (PicklingError|AttributeError): Can't pickle"):
        client.call("box", "lam")
    assert box.calls == [("lam",)]  # it ran: only its answer could not be sent
    with pytest.raises(RpcError, match=r"^box\.lock: TypeError: cannot pickle '_thread\.lock'"):
        client.call("box", "lock")
    with pytest.raises(RpcError, match=r"^box\.bad_error: TypeError: cannot pickle"):
        client.call("box", "bad_error")
    # the same connection goes on
    assert client.call("box", "add", 3, b=4) == {"sum": 7, "args": [3, 4]}
    assert client.call("box", "fast") == "fast"


# 3. concurrency ------------------------------------------------------------------------

def test_a_slow_call_does_not_hold_up_another_threads_call(
        serve: Callable[..., RpcServer]) -> None:
    box = Box()
    server = serve({"box": (box, BOX_CALLS)})
    client = RpcClient(server.address)  # one client, a connection per thread
    order: list[str] = []
    answers: list[str] = []

    def slow_caller() -> None:
        answers.append(client.call("box", "slow"))
        order.append("slow returned")

    caller = threading.Thread(target=slow_caller, daemon=True)
    caller.start()
    try:
        assert box.entered.wait(10), "slow() was never called"
        order.append("slow entered")
        assert client.call("box", "fast") == "fast"
        order.append("fast returned")
        assert caller.is_alive() and answers == []  # still inside slow()
    finally:
        box.release.set()
    caller.join(10)
    assert order == ["slow entered", "fast returned", "slow returned"]
    assert answers == ["slow done"]


# 4. the key and the socket -------------------------------------------------------------

def test_wrong_authkey_is_refused_and_the_server_goes_on(
        serve: Callable[..., RpcServer], caplog: pytest.LogCaptureFixture) -> None:
    box = Box()
    server = serve({"box": (box, BOX_CALLS)})
    address = server.address
    assert stat.S_IMODE(os.stat(address.path).st_mode) == 0o600
    assert stat.S_IMODE(os.stat(address.folder).st_mode) == 0o700
    assert stat.S_ISSOCK(os.stat(address.path).st_mode)
    assert len(address.authkey) == 32

    wrong = copy.copy(address)  # same socket, another key (copy: no new folder)
    wrong.authkey = bytes(b ^ 0xFF for b in address.authkey)
    with caplog.at_level("WARNING", logger="plumeforge.rpc"), \
            pytest.raises(multiprocessing.AuthenticationError):
        RpcClient(wrong).call("box", "add", 1)
    assert RpcClient(address).call("box", "add", 1, 2) == {"sum": 3, "args": [1, 2]}
    assert box.calls == [("add", 1, 2, 1)]  # the refused client called nothing
    assert [r.getMessage() for r in caplog.records
            if r.name == "plumeforge.rpc"] == ["rpc: refused a connection"]


def test_a_client_that_hangs_up_at_once_does_not_stop_the_server(
        serve: Callable[..., RpcServer]) -> None:
    """"a client without the key, or one that hung up at once" is to be refused, and the
    server goes on serving the others."""
    box = Box()
    server = serve({"box": (box, BOX_CALLS)})
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
        s.connect(server.address.path)  # and gone before the handshake
    got: list[object] = []

    def call() -> None:
        try:
            got.append(RpcClient(server.address, connect_timeout_s=1).call("box", "fast"))
        except Exception as err:  # reported below
            got.append(err)

    caller = threading.Thread(target=call, daemon=True)
    caller.start()
    caller.join(3)  # a guard against the hang, not a time measured
    assert not caller.is_alive(), "a correct client is no longer served (its call hangs)"
    assert got == ["fast"]


# 5. events -----------------------------------------------------------------------------

def test_an_event_connection_gets_exactly_its_kinds_in_order(
        serve: Callable[..., RpcServer]) -> None:
    bus = Bus()
    server = serve({}, bus)
    reader = Reader(RpcClient(server.address), ("generation",))
    wait_for(lambda: len(bus.queues) == 1, "the event connection's subscription")

    published: list[Event] = [
        ("generation", {"run_id": "r1", "generation": 0, "best": 1.5}),
        ("job_done", {"worker_id": "w1", "evaluations": 4}),
        ("generation", {"run_id": "r1", "generation": 1, "best": 1.25}),
        ("worker_left", {"worker_id": "w1"}),
        ("run_finished", {"run_id": "r1"}),
        ("generation", {"run_id": "r2", "generation": 0, "best": 9.0}),
    ]
    for event in published:
        bus.publish(*event)
    bus.publish("generation", {"last": True})
    got = reader.until(lambda e: e[1].get("last", False))
    assert got == [e for e in published if e[0] == "generation"] + [("generation",
                                                                       {"last": True})]
    assert reader.got.empty()


def test_status_is_pushed_right_before_each_status_before_event(
        serve: Callable[..., RpcServer]) -> None:
    bus = Bus()
    state = {"count": 0}
    server = serve({}, bus, status=lambda: {"count": state["count"]},
                   status_before=frozenset({"worker_left"}))
    reader = Reader(RpcClient(server.address), ("generation", "worker_left"))
    # pushed with no event at all (and so the subscription is there)
    assert reader.until(lambda e: e[0] == STATUS)[-1] == (STATUS, {"count": 0})

    messages: list[Event] = []
    for k in (1, 2, 3):
        bus.publish("generation", {"generation": k})
        state["count"] = k  # what the status says from the event on
        bus.publish("worker_left", {"worker_id": f"w{k}"})
        messages += reader.until(lambda e: e[0] == "worker_left")
    assert _events_only(messages) == [
        ("generation", {"generation": 1}), ("worker_left", {"worker_id": "w1"}),
        ("generation", {"generation": 2}), ("worker_left", {"worker_id": "w2"}),
        ("generation", {"generation": 3}), ("worker_left", {"worker_id": "w3"})]
    before = [messages[i - 1] for i, m in enumerate(messages) if m[0] == "worker_left"]
    assert before == [(STATUS, {"count": 1}), (STATUS, {"count": 2}), (STATUS, {"count": 3})]


# 6. RemoteCoordinator ------------------------------------------------------------------

class FakeCoordinator:
    """The coordinator's side as RpcServer sees it: COORDINATOR_CALLS and a bus."""

    def __init__(self, bus: Bus) -> None:
        self.bus = bus
        self.calls: list[tuple[Any, ...]] = []
        self.status_calls = 0

    def submit(self, exp: ExperimentConfig, name: str | None = None) -> str:
        self.calls.append(("submit", exp, name))
        return "run-7"

    def pause(self, run_id: str) -> None:
        self.calls.append(("pause", run_id))

    def resume(self, run_id: str) -> None:
        self.calls.append(("resume", run_id))

    def cancel(self, run_id: str) -> None:
        if run_id == "r9":
            raise CoordinatorError("run r9 is finished")
        self.calls.append(("cancel", run_id))

    def busy(self) -> bool:
        return True

    def status(self) -> dict[str, Any]:
        self.status_calls += 1
        return {"snapshot": {"asked": True}, "worker_processes": 0}

    def publish(self, kind: str, data: dict[str, Any]) -> None:
        self.calls.append(("publish", kind))
        self.bus.publish(kind, data)

    def close(self) -> None:  # not in COORDINATOR_CALLS
        self.calls.append(("close",))

    def subscribe(self, maxsize: int = 1000) -> queue.Queue[Event]:
        return self.bus.subscribe(maxsize)

    def unsubscribe(self, q: queue.Queue[Event]) -> None:
        self.bus.unsubscribe(q)


def _run_record(run_id: str, status: str) -> RunRecord:
    return RunRecord(run_id=run_id, name="corner", experiment={"name": "g1_stable_corner"},
                     seed=3, status=status, created_at=100.0, updated_at=160.0,  # type: ignore[arg-type]
                     generations_done=2, best_fitness=0.75, tags=["a"])


def test_the_real_coordinator_has_every_coordinator_call() -> None:
    assert {"submit", "pause", "resume", "cancel", "busy", "status", "publish"} <= \
        COORDINATOR_CALLS
    assert all(callable(getattr(Coordinator, name, None)) for name in COORDINATOR_CALLS)
    assert {"worker_joined", "worker_left"} <= STATUS_BEFORE


def test_remote_coordinator_reads_its_store_and_forwards_the_rest(
        serve: Callable[..., RpcServer]) -> None:
    bus = Bus()
    fake = FakeCoordinator(bus)
    pushed = {"snapshot": {"workers": {"w1": {"processes": 3}}, "dispatcher": {"queued": 2}},
              "worker_processes": 3}
    server = serve({"coordinator": (fake, COORDINATOR_CALLS)}, bus, status=lambda: pushed,
                   status_before=STATUS_BEFORE)
    store = MemoryStore()
    running, finished = _run_record("r1", "running"), _run_record("r2", "finished")
    store.create_run(running)
    store.create_run(finished)
    rpc = RpcClient(server.address)
    remote = RemoteCoordinator(rpc, store, ("generation", "worker_left"))

    # read from its own store
    assert remote.run("r1") == running
    assert remote.wait("r2", timeout=5) == finished
    with pytest.raises(CoordinatorError, match=r"^unknown run 'nope'$"):
        remote.run("nope")
    # forwarded
    exp = load_experiment("g1_stable_corner")
    assert remote.submit(exp, "named") == "run-7"
    remote.pause("r1")
    remote.resume("r1")
    remote.cancel("r1")
    with pytest.raises(CoordinatorError, match=r"^run r9 is finished$"):
        remote.cancel("r9")
    assert remote.busy() is True
    with pytest.raises(RpcError, match=r"^coordinator\.close cannot be called$"):
        rpc.call("coordinator", "close")
    assert [c[0] for c in fake.calls] == ["submit", "pause", "resume", "cancel"]
    submitted = fake.calls[0]
    assert isinstance(submitted[1], ExperimentConfig) and submitted[1] == exp
    assert submitted[1].name == "g1_stable_corner" and submitted[2] == "named"
    assert fake.calls[1:] == [("pause", "r1"), ("resume", "r1"), ("cancel", "r1")]

    # the workers' state as pushed, read without a call
    wait_for(lambda: remote.worker_processes() == 3, "the first pushed status")
    asked = fake.status_calls
    assert remote.snapshot() == pushed["snapshot"]
    assert [remote.worker_processes() for _ in range(3)] == [3, 3, 3]
    assert fake.status_calls == asked

    # events: of its kinds, to every local subscriber, the status already fresh
    q = remote.subscribe()
    remote.publish("generation", {"run_id": "r1", "generation": 3})
    bus.publish("job_done", {"worker_id": "w1", "evaluations": 8})
    pushed = {"snapshot": {"workers": {}}, "worker_processes": 0}  # the worker is gone
    bus.publish("worker_left", {"worker_id": "w1"})
    assert q.get(timeout=10) == ("generation", {"run_id": "r1", "generation": 3})
    assert q.get(timeout=10) == ("worker_left", {"worker_id": "w1"})
    assert remote.worker_processes() == 0 and remote.snapshot() == {"workers": {}}
    assert fake.calls[-1] == ("publish", "generation")

    q2 = remote.subscribe()
    remote.unsubscribe(q)
    bus.publish("generation", {"run_id": "r1", "generation": 4})
    assert q2.get(timeout=10) == ("generation", {"run_id": "r1", "generation": 4})
    assert q.empty()  # unsubscribed: the feed would have put it there before q2


# 7. a client in a process of its own ---------------------------------------------------

def _spawned_client(address: RpcAddress, out: Any) -> None:
    """In a spawned process: a call recorded by the server's Box, a remote error, and the
    generation events until the last."""
    result: dict[str, Any] = {"folder_exists": address.folder.exists()}
    try:
        client = RpcClient(address, connect_timeout_s=10)
        result["recorded"] = client.call("box", "record", os.getpid(), note="from the child")
        result["add"] = client.call("box", "add", 2, 3, scale=10)
        try:
            client.call("box", "finish", "r9")
        except CoordinatorError as err:
            result["error"] = (type(err).__name__, str(err))
        events = []
        for kind, data in client.events(("generation",)):
            events.append((kind, data))
            if data.get("last"):
                break
        result["events"] = events
    except Exception as err:  # reported to the test
        result["failed"] = repr(err)
    out.put(result)


def test_a_client_in_a_spawned_process(serve: Callable[..., RpcServer]) -> None:
    bus = Bus()
    box = Box()
    server = serve({"box": (box, BOX_CALLS)}, bus)
    ctx = multiprocessing.get_context("spawn")
    out = ctx.Queue()
    child = ctx.Process(target=_spawned_client, args=(server.address, out), daemon=True)
    child.start()
    try:
        wait_for(lambda: len(bus.queues) == 1 or child.exitcode is not None,
                 "the child's event connection", 60)
        assert child.exitcode is None, "the child ended before it asked for events"
        bus.publish("generation", {"generation": 0})
        bus.publish("worker_joined", {"worker_id": "w1"})
        bus.publish("generation", {"generation": 1, "last": True})
        result = out.get(timeout=30)
        child.join(30)
    finally:
        if child.is_alive():
            child.kill()
            child.join(5)
    assert child.exitcode == 0
    assert child.pid != os.getpid()
    assert result == {
        "folder_exists": True,  # the same folder: unpickled, not made anew
        "recorded": 1,
        "add": {"sum": 50, "args": [2, 3]},
        "error": ("CoordinatorError", "run r9 is finished"),
        "events": [("generation", {"generation": 0}),
                   ("generation", {"generation": 1, "last": True})],
    }
    assert box.calls == [("record", child.pid, "from the child"), ("add", 2, 3, 10)]


# 8. the server closes ------------------------------------------------------------------

def test_after_close_calls_raise_rpc_error_and_events_end(
        serve: Callable[..., RpcServer]) -> None:
    bus = Bus()
    box = Box()
    server = serve({"box": (box, BOX_CALLS)}, bus, status=lambda: {"n": 1})
    client = RpcClient(server.address, connect_timeout_s=0.2)
    assert client.call("box", "fast") == "fast"
    reader = Reader(client, ("generation",))
    remote = RemoteCoordinator(RpcClient(server.address, connect_timeout_s=0.2),
                               MemoryStore(), ("generation",))
    wait_for(lambda: len(bus.queues) == 2, "both event connections")
    bus.publish("generation", {"generation": 0})
    assert _events_only(reader.until(lambda e: e[0] == "generation")) == [
        ("generation", {"generation": 0})]

    server.close()
    assert not server.address.folder.exists()  # socket and folder removed
    with pytest.raises(RpcError, match=r"went away \(box\.fast\)"):
        client.call("box", "fast")  # a connection it had
    other: list[BaseException] = []

    def fresh() -> None:  # a thread with no connection yet
        try:
            client.call("box", "fast")
        except BaseException as err:  # checked below
            other.append(err)

    thread = threading.Thread(target=fresh, daemon=True)
    thread.start()
    thread.join(10)
    assert len(other) == 1 and isinstance(other[0], RpcError)
    assert "does not answer" in str(other[0])
    assert reader.ended.wait(10), "events() went on after the server closed"
    remote.feed.join(10)
    assert not remote.feed.is_alive()
    wait_for(lambda: bus.queues == [], "the event connections' unsubscribe")
    assert box.calls == []


def _blocked_in_recv(thread: threading.Thread) -> bool:
    frame = sys._current_frames().get(thread.ident or -1)
    return frame is not None and frame.f_code.co_name == "_recv"


def test_close_ends_a_call_connections_thread_cleanly(
        serve: Callable[..., RpcServer], monkeypatch: pytest.MonkeyPatch) -> None:
    """A server thread waiting for its connection's next call ends without an exception
    when the server closes and that client calls again."""
    died: list[str] = []
    monkeypatch.setattr(threading, "excepthook",
                        lambda args: died.append(f"{args.exc_type.__name__}: {args.exc_value}"))
    box = Box()
    server = serve({"box": (box, BOX_CALLS)})
    before = set(threading.enumerate())
    client = RpcClient(server.address)
    assert client.call("box", "fast") == "fast"
    (served,) = [t for t in threading.enumerate() if t.name == "rpc" and t not in before]
    wait_for(lambda: _blocked_in_recv(served), "the server thread to wait for a call")

    server.close()
    with pytest.raises(RpcError):
        client.call("box", "add", 1)
    served.join(10)
    assert not served.is_alive()
    assert box.calls == []
    assert died == []
