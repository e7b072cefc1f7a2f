"""Store faults are not run failures: which errors count as operational, the retry that
waits them out, and a real coordinator whose real SQLite file is full for a while.

The full file is SQLite's own: ``PRAGMA max_page_count`` at the file's size on every
connection the store takes, so the next page a write needs fails with SQLITE_FULL,
"database or disk is full", the error a full disk gives (tests/services/
test_service_store_faults.py fills a real disk under `plumeforge up`, where it can).
"""

from __future__ import annotations

import queue
import sqlite3
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import Engine, event, text
from sqlalchemy.exc import IntegrityError, OperationalError, ProgrammingError

from common.config import load_experiment
from plumeforge.local import local_coordinator
from services.coordinator import Backoff, Coordinator, StoreAbandonedError, StoreRetry
from services.store import SQLAlchemyStore, StoreError, open_store, transient
from tests.services.procs import (
    individuals_per_generation,
    local_reference,
    stored_outcome,
    wait_for,
    write_experiment,
)
from tests.services.store_records import run

_SQLITE_DEFAULT_MAX_PAGES = 1073741823


class FullFile:
    """Makes a real SQLite file full, and not full again: `PRAGMA max_page_count` set on
    every connection the store checks out of its pool."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self.pages: int | None = None
        event.listen(engine, "checkout", self._apply)

    def _apply(self, dbapi_connection: Any, _record: Any, _proxy: Any) -> None:
        cur = dbapi_connection.cursor()
        cur.execute(f"PRAGMA max_page_count={self.pages or _SQLITE_DEFAULT_MAX_PAGES}")
        cur.close()

    def fill(self) -> None:
        """From now on the file cannot grow by one page."""
        with self.engine.connect() as con:
            self.pages = int(con.execute(text("PRAGMA page_count")).scalar_one())

    def free(self) -> None:
        self.pages = None


class Events:
    """Every event of a coordinator, drained by a thread (a subscriber's queue is bounded)."""

    def __init__(self, coordinator: Coordinator) -> None:
        self.coordinator = coordinator
        self.seen: list[tuple[str, dict[str, Any]]] = []
        self._queue = coordinator.subscribe(maxsize=1_000_000)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._drain, daemon=True)
        self._thread.start()

    def _drain(self) -> None:
        while not self._stop.is_set():
            try:
                self.seen.append(self._queue.get(timeout=0.1))
            except queue.Empty:
                continue

    def of(self, kind: str, run_id: str) -> list[dict[str, Any]]:
        return [d for k, d in list(self.seen) if k == kind and d.get("run_id") == run_id]

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        self.coordinator.unsubscribe(self._queue)


# -- which errors are operational -----------------------------------------------------
def _locked(tmp_path: Path) -> OperationalError:
    """A real "database is locked": a write to a file another connection holds."""
    db = tmp_path / "locked.db"
    store = SQLAlchemyStore(f"sqlite:///{db}", busy_timeout=0.1)
    holder = sqlite3.connect(db, isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")
    try:
        with pytest.raises(OperationalError) as caught:
            store.set_campaign_status("none", "finished")
    finally:
        holder.execute("ROLLBACK")
        holder.close()
        store.close()
    return caught.value


def _full(tmp_path: Path) -> OperationalError:
    """A real "database or disk is full", through the store."""
    store = SQLAlchemyStore(f"sqlite:///{tmp_path / 'full.db'}")
    full = FullFile(store.engine)
    full.fill()
    try:
        with pytest.raises(OperationalError) as caught:
            for k in range(100):
                store.create_run(run(f"r{k}"))
    finally:
        store.close()
    return caught.value


def test_operational_faults_are_transient_and_other_errors_are_not(tmp_path: Path) -> None:
    locked, full = _locked(tmp_path), _full(tmp_path)
    assert "database is locked" in str(locked.orig) and transient(locked)
    assert str(full.orig) == "database or disk is full" and transient(full)
    assert getattr(full.orig, "sqlite_errorname", None) == "SQLITE_FULL"
    # SQLite says "OperationalError" for a wrong statement too: not a fault of the store
    con = sqlite3.connect(":memory:")
    with pytest.raises(sqlite3.OperationalError) as no_table:
        con.execute("SELECT * FROM nowhere")
    assert not transient(OperationalError("SELECT", {}, no_table.value))
    assert not transient(no_table.value)
    # a server's OperationalError (PostgreSQL: a lost connection, a shutdown) is one
    assert transient(OperationalError("COMMIT", {}, ConnectionError("server closed")))
    lost = ProgrammingError("SELECT", {}, Exception("closed"), connection_invalidated=True)
    assert transient(lost)
    assert not transient(ProgrammingError("SELECT", {}, Exception("syntax")))
    assert not transient(IntegrityError("INSERT", {}, Exception("UNIQUE")))
    assert not transient(StoreError("generation 3 of run r, expected 2"))
    assert not transient(ValueError("x"))
    # an error built by Python carries no code: its message says what it is
    assert transient(sqlite3.OperationalError("database or disk is full"))


# -- the retry --------------------------------------------------------------------------
def test_the_retry_backs_off_publishes_and_gives_up_when_told(tmp_path: Path) -> None:
    locked = _locked(tmp_path)
    events: list[tuple[str, dict[str, Any]]] = []
    retry = StoreRetry({"run_id": "r1"}, lambda k, d: events.append((k, d)),
                       Backoff(first_s=0.01, longest_s=0.04))
    failures = iter([locked] * 5)

    def flaky() -> int:
        err = next(failures, None)
        if err is not None:
            raise err
        return 42

    assert retry("commit", flaky, until=threading.Event()) == 42
    faults = [d for k, d in events if k == "store_fault"]
    assert [d["retry_in_s"] for d in faults] == [0.01, 0.02, 0.04, 0.04, 0.04]
    assert [d["attempt"] for d in faults] == [1, 2, 3, 4, 5]
    assert {d["run_id"] for d in faults} == {"r1"} and {d["what"] for d in faults} == {"commit"}
    assert faults[0]["error"].startswith("OperationalError: database is locked")
    (recovered,) = [d for k, d in events if k == "store_recovered"]
    assert recovered["faults"] == 5 and recovered["run_id"] == "r1"

    def wrong() -> None:  # not a fault of the store: raised at once, nothing published
        raise StoreError("generation 3 of run r1, expected 2")

    events.clear()
    with pytest.raises(StoreError):
        retry("commit", wrong, until=threading.Event())
    assert events == []

    stop = threading.Event()
    stop.set()

    def down() -> None:
        raise locked

    with pytest.raises(StoreAbandonedError, match="database is locked"):
        retry("status", down, until=stop)
    assert [k for k, _ in events] == ["store_fault"]

    # a write that landed though its answer was lost is not written twice
    calls: list[int] = []

    def lost_answer() -> None:
        calls.append(1)
        raise locked

    assert retry("commit", lost_answer, until=threading.Event(), landed=lambda: True) is None
    assert len(calls) == 1


# -- a real coordinator on a full SQLite file -------------------------------------------
@contextmanager
def _live(db: Path) -> Iterator[tuple[Coordinator, FullFile, Events]]:
    store = open_store(db)
    assert isinstance(store, SQLAlchemyStore)
    full = FullFile(store.engine)
    with local_coordinator(store, workers=1) as coordinator:
        events = Events(coordinator)
        try:
            yield coordinator, full, events
        finally:
            events.close()


@pytest.mark.parametrize("at", ["commit", "finish"])
def test_a_full_store_pauses_the_run_which_then_ends_identical(tmp_path: Path, at: str) -> None:
    """The file becomes full right after generation 1's commit (the next commit fails),
    or right after the last one (the validation's writes fail): the run waits, keeps what
    it evaluated, and once there is room again ends as an undisturbed run."""
    generations = 6
    path = write_experiment(tmp_path, name="full", population=120, generations=generations)
    reference = local_reference(path)
    db = tmp_path / "run.db"
    with _live(db) as (coordinator, full, events):
        forward = coordinator._event
        fill_after = 1 if at == "commit" else generations - 1

        def fill_on_commit(kind: str, data: dict[str, Any]) -> None:  # the commit thread
            if kind == "generation" and data["generation"] == fill_after:
                full.fill()
            forward(kind, data)

        coordinator._event = fill_on_commit  # type: ignore[method-assign]  # before the launch
        run_id = coordinator.submit(load_experiment(path))
        wait_for(lambda: len(events.of("store_fault", run_id)) >= 3, 300, "three store faults")
        held = coordinator.run(run_id)
        assert held.status == "running" and held.generations_done == fill_after + 1
        wait_for(lambda: len(events.of("store_fault", run_id)) >= 4, 60, "a fourth fault")
        assert coordinator.run(run_id).generations_done == held.generations_done  # no progress
        full.free()
        done = coordinator.wait(run_id, timeout=300)
        faults, recovered = events.of("store_fault", run_id), events.of("store_recovered", run_id)
    assert done.status == "finished", done.message
    assert {f["error"] for f in faults} == {"OperationalError: database or disk is full"}
    assert [f["retry_in_s"] for f in faults[:4]] == [0.5, 1.0, 2.0, 4.0]
    what = {f["what"] for f in faults}
    if at == "commit":
        assert what == {f"commit of generation {fill_after + 1}"}
    else:
        assert what <= {"validation", "trajectories", "status"}
    assert [r["what"] for r in recovered] == sorted(what)[:1] and recovered[0]["faults"] >= 4
    outcome = stored_outcome(db, run_id)
    assert outcome["best_fitness"] == reference["best_fitness"]
    assert outcome["population_sha256"] == reference["population_sha256"]
    assert outcome["genome_sha256"] == reference["genome_sha256"]
    per_generation = individuals_per_generation(db)
    assert sorted(per_generation) == list(range(generations))
    assert all(rows == distinct for rows, distinct in per_generation.values())  # each once
    assert per_generation[0][0] == 120
