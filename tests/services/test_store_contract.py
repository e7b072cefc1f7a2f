"""One contract suite over every store: MemoryStore, and SQLAlchemyStore on a SQLite file
and on a real PostgreSQL server (tests/postgres.py starts one; PLUMEFORGE_TEST_POSTGRES_URL
names another: a server where the suite may create and drop its own databases)."""

from __future__ import annotations

import dataclasses
import functools
import struct
import threading
import time
import zlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import sqlalchemy as sa

from common.campaign import load_campaign, parse_campaign
from services.store import (
    CampaignRecord,
    CampaignRunRecord,
    JobRecord,
    MemoryStore,
    RequestedValidationRecord,
    SQLAlchemyStore,
    Store,
    StoreError,
    ValidationRecord,
    WorkerRecord,
)
from tests.services import store_records as rec

_TEST_DB = "plumeforge_contract"


@functools.cache
def _migrated(url: str) -> str:
    """The suite's own database, created and migrated to head once per process."""
    _admin(url, f"DROP DATABASE IF EXISTS {_TEST_DB} WITH (FORCE)", f"CREATE DATABASE {_TEST_DB}")
    test_url = sa.make_url(url).set(database=_TEST_DB).render_as_string(hide_password=False)
    SQLAlchemyStore(test_url).close()
    return test_url


def _admin(url: str, *statements: str) -> None:
    engine = sa.create_engine(url, isolation_level="AUTOCOMMIT")
    with engine.connect() as conn:
        for sql in statements:
            conn.exec_driver_sql(sql)
    engine.dispose()


def _fresh_postgres(url: str) -> SQLAlchemyStore:
    """A store on the migrated database with every table emptied (the schema and its
    revision stay: migrating again per test would triple the suite's time)."""
    store = SQLAlchemyStore(_migrated(url))
    tables = [t for t in sa.inspect(store.engine).get_table_names() if t != "alembic_version"]
    with store.engine.begin() as conn:
        conn.exec_driver_sql(f"TRUNCATE {', '.join(tables)} CASCADE")
    return store


# sqlite-portable: the upsert every dialect without its own takes (sqlite and postgresql
# use INSERT ... ON CONFLICT)
@pytest.fixture(params=["memory", "sqlite", "sqlite-portable", "postgresql"])
def store(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Store]:
    if request.param == "memory":
        s: Store = MemoryStore()
    elif request.param.startswith("sqlite"):
        s = SQLAlchemyStore(f"sqlite:///{tmp_path / 'store.db'}",
                            native_upsert=request.param == "sqlite")
    else:
        s = _fresh_postgres(request.getfixturevalue("postgres_url"))
    yield s
    s.close()


def _bits(x: float) -> str:
    return struct.pack(">d", x).hex()


# runs -------------------------------------------------------------------------------
def test_run_round_trip(store: Store) -> None:
    store.create_run(rec.run("r1"))
    assert store.get_run("r1") == rec.run("r1")
    got = store.get_run("r1")
    assert got.generations_done == 0 and got.engine_state is None and got.best_fitness is None
    assert got.experiment["nested"] == {"a": [[1.5, None]]}


def test_duplicate_and_unknown_runs_raise(store: Store) -> None:
    store.create_run(rec.run("r1"))
    with pytest.raises(StoreError, match="r1 exists"):
        store.create_run(rec.run("r1", created_at=5.0))
    assert store.get_run("r1").created_at == 100.0
    with pytest.raises(StoreError, match="unknown run nope"):
        store.get_run("nope")
    with pytest.raises(StoreError, match="status 'bogus'"):
        store.create_run(rec.run("r2", status="bogus"))
    assert [r.run_id for r in store.list_runs()] == ["r1"]


def test_list_runs_oldest_first_and_by_status(store: Store) -> None:
    for run_id, t in (("b", 300.0), ("a", 100.0), ("c", 200.0)):
        store.create_run(rec.run(run_id, created_at=t))
    store.set_run_status("c", "running")
    assert [r.run_id for r in store.list_runs()] == ["a", "c", "b"]
    assert [r.run_id for r in store.list_runs("running")] == ["c"]
    assert [r.run_id for r in store.list_runs("queued")] == ["a", "b"]
    assert store.list_runs("failed") == []


def test_set_run_status(store: Store) -> None:
    store.create_run(rec.run("r1"))
    before = time.time()
    store.set_run_status("r1", "failed", "worker pool died")
    got = store.get_run("r1")
    assert (got.status, got.message) == ("failed", "worker pool died")
    assert got.updated_at >= before and got.created_at == 100.0
    store.set_run_status("r1", "running")
    assert (store.get_run("r1").status, store.get_run("r1").message) == ("running", "")
    with pytest.raises(StoreError, match="unknown run"):
        store.set_run_status("nope", "running")
    with pytest.raises(StoreError, match="not one of"):
        store.set_run_status("r1", "exploded")  # type: ignore[arg-type]
    assert store.get_run("r1").status == "running"


# generations ------------------------------------------------------------------------
def test_commit_generation_advances_the_run(store: Store) -> None:
    store.create_run(rec.run("r1"))
    for g in range(3):
        rec.commit(store, "r1", g)
    got = store.get_run("r1")
    assert got.generations_done == 3
    assert got.engine_state == rec.state(2)
    assert got.best_fitness == 8.0  # generation 2's best
    assert [g.generation for g in store.list_generations("r1")] == [0, 1, 2]
    assert store.list_generations("r1")[1] == rec.generation("r1", 1)


def test_a_run_read_without_its_state(store: Store) -> None:
    """with_state=False: every field as read with it, but no engine state (the API's lists
    and lookups do not load the population's blob)."""
    for run_id, t in (("a", 100.0), ("b", 200.0)):
        store.create_run(rec.run(run_id, created_at=t))
    for g in range(2):
        rec.commit(store, "a", g)
    full, light = store.get_run("a"), store.get_run("a", with_state=False)
    assert full.engine_state == rec.state(1) and light.engine_state is None
    assert dataclasses.replace(light, engine_state=full.engine_state) == full
    listed = store.list_runs(with_state=False)
    assert [r.run_id for r in listed] == ["a", "b"]
    assert [r.engine_state for r in listed] == [None, None]
    assert [dataclasses.replace(r, engine_state=None) for r in store.list_runs()] == listed
    assert store.get_run("a").engine_state == rec.state(1)  # the stored state is untouched
    with pytest.raises(StoreError, match="unknown run nope"):
        store.get_run("nope", with_state=False)


@pytest.mark.parametrize("bad", [0, 2, 5, -1])
def test_gap_or_repeat_raises_and_writes_nothing(store: Store, bad: int) -> None:
    store.create_run(rec.run("r1"))
    rec.commit(store, "r1", 0)
    before_run = store.get_run("r1")
    with pytest.raises(StoreError, match=f"generation {bad} is not the next one"):
        store.commit_generation(rec.generation("r1", bad, best=-99.0),
                                rec.individuals("r1", bad, 6), b"other",
                                [rec.trajectory("r1", bad)[0]])
    assert store.get_run("r1") == before_run
    assert store.list_generations("r1") == [rec.generation("r1", 0)]
    assert store.list_individuals("r1", 0) == rec.individuals("r1", 0)
    if bad != 0:
        assert store.list_individuals("r1", bad) == []
    assert store.list_trajectories("r1") == []
    rec.commit(store, "r1", 1)  # the right next one still works
    assert store.get_run("r1").generations_done == 2


def test_commit_to_unknown_run_raises(store: Store) -> None:
    with pytest.raises(StoreError, match="unknown run ghost"):
        rec.commit(store, "ghost", 0)
    assert store.list_generations("ghost") == []


def test_mismatched_batch_raises_and_writes_nothing(store: Store) -> None:
    store.create_run(rec.run("r1"))
    foreign = rec.individuals("r1", 0, 3) + rec.individuals("r1", 1, 1)
    with pytest.raises(StoreError, match="committed with generation 0"):
        store.commit_generation(rec.generation("r1", 0), foreign, b"s")
    twice = rec.individuals("r1", 0, 3) + rec.individuals("r1", 0, 1)
    with pytest.raises(StoreError, match="duplicate individual index"):
        store.commit_generation(rec.generation("r1", 0), twice, b"s")
    assert store.get_run("r1").generations_done == 0
    assert store.list_generations("r1") == [] and store.list_individuals("r1", 0) == []


def test_list_generations_since(store: Store) -> None:
    store.create_run(rec.run("r1"))
    store.create_run(rec.run("r2", created_at=101.0))
    for g in range(5):
        rec.commit(store, "r1", g)
    rec.commit(store, "r2", 0)
    assert [g.generation for g in store.list_generations("r1", since=3)] == [3, 4]
    assert [g.generation for g in store.list_generations("r1", since=0)] == [0, 1, 2, 3, 4]
    assert store.list_generations("r1", since=5) == []
    assert [g.run_id for g in store.list_generations("r2")] == ["r2"]


def test_individuals_round_trip_exactly(store: Store) -> None:
    store.create_run(rec.run("r1"))
    n = len(rec.FITNESS_VALUES)
    inds = rec.individuals("r1", 0, n)
    store.commit_generation(rec.generation("r1", 0), list(reversed(inds)), rec.state(0))
    got = store.list_individuals("r1", 0)
    assert got == inds  # ordered by index whatever the commit order
    assert [_bits(i.fitness) for i in got] == [_bits(f) for f in rec.FITNESS_VALUES]
    assert got[0].payload == {"sym": [0, 0, 3], "par": [[0.0, None], [None, None]],
                              "label": "ind-0", "ok": True, "empty": []}
    assert got[2].metrics[1] == {"fitness": 4.0, "success": 1.0, "time_s": 33.5}


def test_json_values_round_trip_bit_for_bit(store: Store) -> None:
    """Payloads and metrics: edge floats keep their bits, text and nesting survive."""
    floats = [-0.0, 5e-324, 1.7976931348623157e308, 0.1, 1e-7, 1e16, 2.0 ** -1074 * 3]
    store.create_run(rec.run("r1"))
    ind = rec.individuals("r1", 0, 1)[0]
    payload = {"sym": [0, 2**40], "par": [floats, [None]], "text": "é \u2028 \"q\"",
               "nested": {"1": [{"a": []}]}}
    metrics = [dict(zip("abcdefg", floats, strict=True))]
    edge = type(ind)(**{**ind.__dict__, "payload": payload, "metrics": metrics})
    store.commit_generation(rec.generation("r1", 0), [edge], b"s")
    got = store.list_individuals("r1", 0)[0]
    assert got.payload == payload and got.metrics == metrics
    assert [_bits(x) for x in got.payload["par"][0]] == [_bits(x) for x in floats]
    assert [_bits(x) for x in got.metrics[0].values()] == [_bits(x) for x in floats]


def test_nan_fitness_survives(store: Store) -> None:
    store.create_run(rec.run("r1"))
    ind = rec.individuals("r1", 0, 1)[0]
    nan_ind = type(ind)(**{**ind.__dict__, "fitness": float("nan")})
    store.commit_generation(rec.generation("r1", 0, best=float("nan")), [nan_ind], b"s")
    assert np.isnan(store.list_individuals("r1", 0)[0].fitness)
    assert np.isnan(store.list_generations("r1")[0].best_fitness)
    assert store.get_run("r1").best_fitness is None


def test_engine_state_bytes_exact(store: Store) -> None:
    store.create_run(rec.run("r1"))
    blob = np.random.default_rng(3).bytes(300_000) + b"\x00" * 10
    store.commit_generation(rec.generation("r1", 0), rec.individuals("r1", 0), blob)
    assert store.get_run("r1").engine_state == blob
    assert len(store.get_run("r1").engine_state or b"") == 300_010


def test_stored_data_is_detached_from_callers(store: Store) -> None:
    store.create_run(rec.run("r1"))
    inds = rec.individuals("r1", 0)
    store.commit_generation(rec.generation("r1", 0), inds, b"s")
    inds[0].payload["sym"].append(99)
    inds[0].metrics.clear()
    read = store.list_individuals("r1", 0)
    read[1].payload["par"][0][0] = -1.0
    store.get_run("r1").experiment["population"] = 0
    again = store.list_individuals("r1", 0)
    assert again[0].payload["sym"] == [0, 0, 3] and len(again[0].metrics) == 2
    assert again[1].payload["par"][0][0] == 0.5
    assert store.get_run("r1").experiment["population"] == 4


# trajectories and validations -------------------------------------------------------
def test_trajectories_round_trip(store: Store) -> None:
    store.create_run(rec.run("r1"))
    best0, array0 = rec.trajectory("r1", 0, steps=40, robots=2)
    store.commit_generation(rec.generation("r1", 0), rec.individuals("r1", 0), b"s", [best0])
    vals = [rec.trajectory("r1", 0, "validation", k) for k in (1, 0)]
    store.add_trajectories([v for v, _ in vals])
    got = store.list_trajectories("r1")
    assert [(t.generation, t.kind, t.index) for t in got] == [
        (0, "best", 0), (0, "validation", 0), (0, "validation", 1)]
    assert got[0] == best0 and got[0].shape == (40, 2, 3)
    decoded = np.frombuffer(zlib.decompress(got[0].data), np.float32).reshape(got[0].shape)
    np.testing.assert_array_equal(decoded, array0)
    assert got[2].meta == {"seed": 8, "poses": [[0.0, 1.5, None]], "outcome": "found"}
    assert [t.index for t in store.list_trajectories("r1", 0, "validation")] == [0, 1]
    assert store.list_trajectories("r1", 1) == [] and store.list_trajectories("r2") == []


def test_add_trajectories_replaces_same_key(store: Store) -> None:
    store.create_run(rec.run("r1"))
    old, _ = rec.trajectory("r1", 3, "validation", 0, steps=10)
    new, array = rec.trajectory("r1", 3, "validation", 0, steps=20)
    store.add_trajectories([old])
    store.add_trajectories([new])
    got = store.list_trajectories("r1", kind="validation")
    assert len(got) == 1 and got[0].shape == (20, 3, 3)
    assert zlib.decompress(got[0].data) == array.tobytes()
    with pytest.raises(StoreError, match="unknown run ghost"):
        store.add_trajectories([rec.trajectory("ghost", 0)[0]])


def test_validations(store: Store) -> None:
    store.create_run(rec.run("r1"))
    store.add_validation(ValidationRecord("r1", 10, {"success_rate": 0.9,
                                                     "median_duration_s": None}, 5.0))
    store.add_validation(ValidationRecord("r1", 2, {"success_rate": 0.5}, 4.0))
    store.add_validation(ValidationRecord("r1", 10, {"success_rate": 0.95}, 6.0))
    got = store.list_validations("r1")
    assert [(v.generation, v.summary["success_rate"], v.created_at) for v in got] == [
        (2, 0.5, 4.0), (10, 0.95, 6.0)]
    with pytest.raises(StoreError, match="unknown run"):
        store.add_validation(ValidationRecord("ghost", 0, {}, 1.0))
    assert store.list_validations("ghost") == []


def test_every_runs_validations_at_once(store: Store) -> None:
    for run_id in ("r2", "r1"):
        store.create_run(rec.run(run_id))
        store.add_validation(ValidationRecord(run_id, 3, {"success_rate": 0.5}, 4.0))
    store.add_validation(ValidationRecord("r1", 1, {"success_rate": 0.25}, 3.0))
    assert [(v.run_id, v.generation) for v in store.list_validations()] == [
        ("r1", 1), ("r1", 3), ("r2", 3)]


def test_run_tags(store: Store) -> None:
    store.create_run(rec.run("r1"))
    before = store.get_run("r1")
    store.set_run_tags("r1", ["g1", "baseline", "g1", "ch4:stable"])
    got = store.get_run("r1")
    assert got.tags == ["g1", "baseline", "ch4:stable"]  # repeats dropped, order kept
    assert got.updated_at == before.updated_at and got.status == before.status
    assert store.list_runs()[0].tags == got.tags
    for bad, match in ((["has space"], "is not 1..32"), ([""], "is not 1..32"),
                       (["x" * 33], "is not 1..32"), ([f"t{k}" for k in range(17)], "at most 16")):
        with pytest.raises(StoreError, match=match):
            store.set_run_tags("r1", bad)
    assert store.get_run("r1").tags == got.tags  # a refused change writes nothing
    store.set_run_tags("r1", [])
    assert store.get_run("r1").tags == []
    with pytest.raises(StoreError, match="unknown run ghost"):
        store.set_run_tags("ghost", ["a"])


def _requested(vid: str, run_id: str = "r1", created: float = 5.0,
               **kw: object) -> RequestedValidationRecord:
    return RequestedValidationRecord(vid, run_id, {"instances": 3, "generation": 2},
                                     "best of generation 2", created_at=created,
                                     **{"status": "running", **kw})  # type: ignore[arg-type]


def test_requested_validations(store: Store) -> None:
    store.create_run(rec.run("r1"))
    store.create_run(rec.run("r2"))
    store.put_requested_validation(_requested("v2", created=7.0))
    store.put_requested_validation(_requested("v1", created=6.0))
    store.put_requested_validation(_requested("v3", "r2"))
    done = _requested("v1", created=6.0, status="finished", finished_at=9.5,
                      result={"success_rate": 0.5, "episodes": [{"success": 1.0}]})
    store.put_requested_validation(done)  # replaced by id
    assert store.list_requested_validations("r1") == [done, _requested("v2", created=7.0)]
    assert [v.validation_id for v in store.list_requested_validations()] == ["v3", "v1", "v2"]
    with pytest.raises(StoreError, match="status 'lost'"):
        store.put_requested_validation(_requested("v4", status="lost"))
    with pytest.raises(StoreError, match="unknown run ghost"):
        store.put_requested_validation(_requested("v5", "ghost"))
    store.delete_run("r1")
    assert [v.validation_id for v in store.list_requested_validations()] == ["v3"]


# jobs and workers -------------------------------------------------------------------
def _job(job_id: str, generation: int, state: str = "queued", attempt: int = 0,
         worker: str | None = None) -> JobRecord:
    return JobRecord(job_id=job_id, run_id="r1", generation=generation, attempt=attempt,
                     state=state, worker_id=worker,  # type: ignore[arg-type]
                     lease_deadline=None if worker is None else 1234.5,
                     indices=[3 * generation, 3 * generation + 1], updated_at=10.0 + attempt)


def test_jobs_upsert_and_list(store: Store) -> None:
    store.create_run(rec.run("r1"))
    store.upsert_jobs([_job("j1", 0), _job("j0", 0), _job("j2", 1)])
    store.upsert_jobs([_job("j1", 0, "running", attempt=2, worker="w7"), _job("j3", 1)])
    got = store.list_jobs("r1")
    assert [j.job_id for j in got] == ["j0", "j1", "j2", "j3"]
    assert got[1] == _job("j1", 0, "running", attempt=2, worker="w7")
    assert got[1].lease_deadline == 1234.5 and got[2].indices == [3, 4]
    assert [j.job_id for j in store.list_jobs("r1", generation=1)] == ["j2", "j3"]
    store.upsert_jobs([_job("j2", 1, "done"), _job("j2", 1, "requeued", attempt=1)])
    assert store.list_jobs("r1", 1)[0].state == "requeued"  # last of a batch wins
    with pytest.raises(StoreError, match="unknown run"):
        store.upsert_jobs([JobRecord("jx", "ghost", 0, 0, "queued", None, None, [], 0.0)])
    with pytest.raises(StoreError, match="state 'lost'"):
        store.upsert_jobs([_job("j9", 0, "lost")])
    assert len(store.list_jobs("r1")) == 4


def test_dropping_unfinished_jobs_keeps_the_done_ones(store: Store) -> None:
    store.create_run(rec.run("r1"))
    store.create_run(rec.run("r2"))
    store.upsert_jobs([_job("a", 0, "done"), _job("b", 1, "queued"), _job("c", 1, "running"),
                       _job("d", 1, "requeued"), _job("e", 1, "cancelled")])
    store.upsert_jobs([JobRecord("x", "r2", 0, 1, "queued", None, None, [0], 0.0)])
    assert store.drop_unfinished_jobs("r1") == 4
    assert [j.job_id for j in store.list_jobs("r1")] == ["a"]
    assert [j.job_id for j in store.list_jobs("r2")] == ["x"]  # another run's rows stay
    assert store.drop_unfinished_jobs("r1") == 0
    with pytest.raises(StoreError, match="unknown run"):
        store.drop_unfinished_jobs("ghost")


def test_commit_generation_upserts_its_jobs_in_the_same_transaction(store: Store) -> None:
    store.create_run(rec.run("r1"))
    store.upsert_jobs([_job("j0", 0), _job("j1", 0)])  # queued when generation 0 went out
    done = [_job("j0", 0, "done", worker="w1"), _job("j1", 0, "done", worker="w2")]
    store.commit_generation(rec.generation("r1", 0), rec.individuals("r1", 0), b"s0", [],
                            [*done, _job("j2", 1)])
    got = store.list_jobs("r1")
    assert [(j.job_id, j.state, j.worker_id) for j in got] == [
        ("j0", "done", "w1"), ("j1", "done", "w2"), ("j2", "queued", None)]
    assert store.get_run("r1").generations_done == 1
    # a refused generation writes none of its job rows
    with pytest.raises(StoreError, match="generation 0 is not the next one"):
        store.commit_generation(rec.generation("r1", 0), rec.individuals("r1", 0), b"x", [],
                                [_job("j2", 1, "done", worker="w1"), _job("j9", 2)])
    assert [(j.job_id, j.state) for j in store.list_jobs("r1")] == [
        ("j0", "done"), ("j1", "done"), ("j2", "queued")]
    # a bad job row refuses the whole generation
    with pytest.raises(StoreError, match="state 'lost'"):
        store.commit_generation(rec.generation("r1", 1), rec.individuals("r1", 1), b"s1", [],
                                [_job("j2", 1, "lost")])
    assert store.get_run("r1").generations_done == 1 and store.list_individuals("r1", 1) == []
    assert store.list_jobs("r1", 1)[0].state == "queued"


def test_rewind_run_deletes_the_later_generations_and_only_them(store: Store) -> None:
    store.create_run(rec.run("r1"))
    store.create_run(rec.run("r2", created_at=101.0))
    for g in range(4):
        store.commit_generation(rec.generation("r1", g), rec.individuals("r1", g), rec.state(g),
                                [rec.trajectory("r1", g)[0]], [_job(f"j{g}", g, "done", 1, "w")])
    rec.commit(store, "r2", 0)
    assert store.rewind_run("r1", 2, b"state after 1") == 2
    run = store.get_run("r1")
    assert (run.generations_done, run.engine_state, run.best_fitness) == (2, b"state after 1",
                                                                          9.0)
    assert [g.generation for g in store.list_generations("r1")] == [0, 1]
    assert store.list_individuals("r1", 2) == [] and store.list_individuals("r1", 3) == []
    assert store.list_individuals("r1", 1) == rec.individuals("r1", 1)
    assert [t.generation for t in store.list_trajectories("r1")] == [0, 1]
    assert [j.generation for j in store.list_jobs("r1")] == [0, 1]
    assert store.get_run("r2").generations_done == 1  # another run is untouched
    # generation 2 is the next one again, and commits as before
    rec.commit(store, "r1", 2)
    assert store.get_run("r1").generations_done == 3
    assert store.rewind_run("r1", 0, b"init") == 3
    assert store.get_run("r1").best_fitness is None and store.list_generations("r1") == []
    assert store.rewind_run("r1", 0, b"init") == 0  # to where it is: nothing to delete
    for bad in (-1, 1):
        with pytest.raises(StoreError, match="cannot go back to generation"):
            store.rewind_run("r1", bad, b"x")
    with pytest.raises(StoreError, match="unknown run"):
        store.rewind_run("nope", 0, b"x")


def test_workers_upsert_and_live_only(store: Store) -> None:
    store.upsert_worker(WorkerRecord("w2", "hostB", 4, 20.0, None, 0, 0.0))
    store.upsert_worker(WorkerRecord("w1", "hostA", 2, 10.0, None, 0, 0.0))
    store.upsert_worker(WorkerRecord("w3", "hostC", 1, 30.0, None, 0, 0.0))
    store.upsert_worker(WorkerRecord("w1", "hostA", 2, 10.0, 50.0, 400, 10.0))
    assert [w.worker_id for w in store.list_workers()] == ["w1", "w2", "w3"]
    assert [w.worker_id for w in store.list_workers(live_only=True)] == ["w2", "w3"]
    assert store.list_workers()[0] == WorkerRecord("w1", "hostA", 2, 10.0, 50.0, 400, 10.0)


def test_close_open_workers_sets_left_at_on_the_open_rows_only(store: Store) -> None:
    """What a starting coordinator does to the rows a killed one left open."""
    store.upsert_worker(WorkerRecord("w2", "hostB", 4, 20.0, None, 80, 4.0))
    store.upsert_worker(WorkerRecord("w1", "hostA", 2, 10.0, 50.0, 400, 10.0))
    store.upsert_worker(WorkerRecord("w3", "hostC", 1, 30.0, None, 0, 0.0))
    assert store.close_open_workers(99.5) == ["w2", "w3"]
    assert store.list_workers() == [WorkerRecord("w1", "hostA", 2, 10.0, 50.0, 400, 10.0),
                                    WorkerRecord("w2", "hostB", 4, 20.0, 99.5, 80, 4.0),
                                    WorkerRecord("w3", "hostC", 1, 30.0, 99.5, 0, 0.0)]
    assert store.list_workers(live_only=True) == []
    assert store.close_open_workers(120.0) == []  # nothing open: nothing changes
    assert [w.left_at for w in store.list_workers()] == [50.0, 99.5, 99.5]
    store.upsert_worker(WorkerRecord("w3", "hostC", 1, 130.0, None, 0, 0.0))  # it is back
    assert [w.worker_id for w in store.list_workers(live_only=True)] == ["w3"]


def test_concurrent_writers_in_one_process(store: Store) -> None:
    """The coordinator's threads (run loops, API) share one store."""
    run_ids = [f"t{k}" for k in range(4)]
    for k, run_id in enumerate(run_ids):
        store.create_run(rec.run(run_id, created_at=float(k)))
    errors: list[BaseException] = []

    def loop(run_id: str) -> None:
        try:
            for g in range(5):
                rec.commit(store, run_id, g, n=20)
                store.upsert_jobs([JobRecord(f"{run_id}-{g}", run_id, g, 0, "done", "w", None,
                                             [g], 1.0)])
        except BaseException as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=loop, args=(r,)) for r in run_ids]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    for run_id in run_ids:
        assert store.get_run(run_id).generations_done == 5
        assert len(store.list_individuals(run_id, 4)) == 20
        assert len(store.list_jobs(run_id)) == 5


def test_delete_run_removes_it_and_only_it(store: Store) -> None:
    for run_id in ("r1", "r2"):
        store.create_run(rec.run(run_id))
        rec.commit(store, run_id, 0)
        store.add_trajectories([rec.trajectory(run_id, 0)[0]])
        store.add_validation(ValidationRecord(run_id, 0, {"success_rate": 0.5}, 4.0))
    store.upsert_jobs([_job("j1", 0)])  # a job of r1
    store.upsert_worker(WorkerRecord("w1", "host", 2, 1.0, None, 10, 1.5))
    kept = (store.get_run("r2"), store.list_generations("r2"), store.list_individuals("r2", 0),
            store.list_trajectories("r2"), store.list_validations("r2"))
    store.delete_run("r1")
    with pytest.raises(StoreError, match="unknown run"):
        store.get_run("r1")
    assert [r.run_id for r in store.list_runs()] == ["r2"]
    assert store.list_generations("r1") == [] and store.list_individuals("r1", 0) == []
    assert store.list_trajectories("r1") == [] and store.list_validations("r1") == []
    assert store.list_jobs("r1") == []
    assert (store.get_run("r2"), store.list_generations("r2"), store.list_individuals("r2", 0),
            store.list_trajectories("r2"), store.list_validations("r2")) == kept
    assert [w.worker_id for w in store.list_workers()] == ["w1"]
    with pytest.raises(StoreError, match="unknown run"):
        store.delete_run("r1")
    store.create_run(rec.run("r1"))  # the id is free again, with a fresh history
    rec.commit(store, "r1", 0)


# campaigns --------------------------------------------------------------------------
def _runs(store: Store, *run_ids: str) -> None:
    for k, run_id in enumerate(run_ids):
        store.create_run(rec.run(run_id, created_at=100.0 + k))


def _links(store: Store, campaign_id: str) -> list[tuple[int, int, str]]:
    return [(r.cell, r.trial, r.run_id) for r in store.list_campaign_runs(campaign_id)]


def test_campaign_round_trip(store: Store) -> None:
    made = rec.campaign("c1", created_at=1.7e9 + 1 / 3)
    store.create_campaign(made)
    got = store.get_campaign("c1")
    assert got == made and store.list_campaigns() == [made]
    assert (got.status, got.message, got.updated_at) == ("running", "", 1.7e9 + 1 / 3)
    assert _bits(got.created_at) == _bits(1.7e9 + 1 / 3)
    assert got.config["factors"]["approach"]["GPI"] == {
        "method": "gpi", "infotaxis": {"params_file": "ei_{environment}_{start}"}}
    assert got.config["base"]["nested"] == {"a": [[1.5, None]]}
    assert got.config["first_seed"] == 2**40 and got.config["description"].endswith('"é"')
    assert [_bits(x) for x in got.config["floats"]] == [
        _bits(x) for x in (1 / 3, 5e-324, 1.7976931348623157e308, -2.5, 1e-300)]
    assert store.list_campaign_runs("c1") == []


def test_a_real_campaign_config_round_trips(store: Store) -> None:
    """configs/campaigns/smoke.yaml with its base written out, as campaign.json holds it."""
    smoke = load_campaign("smoke")
    frozen = smoke.model_copy(update={"base": smoke.base_experiment().model_dump(mode="json")})
    config = frozen.model_dump(mode="json")
    store.create_campaign(CampaignRecord("smoke-1", smoke.name, config, "running", 5.0, 5.0))
    back = parse_campaign(store.get_campaign("smoke-1").config)
    assert back == frozen and store.get_campaign("smoke-1").config == config
    assert [c.experiment for c in back.cells()] == [c.experiment for c in smoke.cells()]
    assert len(back.cells()) == 2 and back.trials == 5


def test_duplicate_and_unknown_campaigns_raise(store: Store) -> None:
    store.create_campaign(rec.campaign("c1"))
    with pytest.raises(StoreError, match="campaign c1 exists"):
        store.create_campaign(rec.campaign("c1", created_at=5.0))
    assert store.get_campaign("c1").created_at == 50.0
    with pytest.raises(StoreError, match="unknown campaign nope"):
        store.get_campaign("nope")
    with pytest.raises(StoreError, match="campaign status 'paused' is not one of "
                                         "running, finished, cancelled"):
        store.create_campaign(rec.campaign("c2", status="paused"))  # a run status only
    with pytest.raises(StoreError, match="campaign status 'bogus'"):
        store.list_campaigns("bogus")  # type: ignore[arg-type]
    assert [c.campaign_id for c in store.list_campaigns()] == ["c1"]


def test_list_campaigns_oldest_first_and_by_status(store: Store) -> None:
    for campaign_id, t in (("b", 300.0), ("a", 100.0), ("c", 200.0), ("a2", 100.0)):
        store.create_campaign(rec.campaign(campaign_id, created_at=t))
    store.set_campaign_status("c", "finished")
    store.set_campaign_status("b", "cancelled", "user")
    assert [c.campaign_id for c in store.list_campaigns()] == ["a", "a2", "c", "b"]
    assert [c.campaign_id for c in store.list_campaigns("running")] == ["a", "a2"]
    assert [c.campaign_id for c in store.list_campaigns("finished")] == ["c"]
    assert [c.campaign_id for c in store.list_campaigns("cancelled")] == ["b"]
    store.set_campaign_status("a", "finished")
    store.set_campaign_status("a2", "finished")
    assert store.list_campaigns("running") == []


def test_set_campaign_status(store: Store) -> None:
    store.create_campaign(rec.campaign("c1"))
    before = time.time()
    store.set_campaign_status("c1", "cancelled", "stopped by the user")
    got = store.get_campaign("c1")
    assert (got.status, got.message) == ("cancelled", "stopped by the user")
    assert got.updated_at >= before and got.created_at == 50.0
    assert got.config == rec.campaign("c1").config and got.name == "campaign c1"
    store.set_campaign_status("c1", "running")
    assert (store.get_campaign("c1").status, store.get_campaign("c1").message) == ("running", "")
    with pytest.raises(StoreError, match="unknown campaign nope"):
        store.set_campaign_status("nope", "finished")
    with pytest.raises(StoreError, match="campaign status 'failed' is not one of"):
        store.set_campaign_status("c1", "failed")  # type: ignore[arg-type]
    assert store.get_campaign("c1").status == "running"


def test_campaign_runs_by_trial_then_cell(store: Store) -> None:
    store.create_campaign(rec.campaign("c1"))
    store.create_campaign(rec.campaign("c2", created_at=60.0))
    cells, trials = 3, 2
    run_ids = [f"r-c{c}-s{t}" for c in range(cells) for t in range(trials)]
    _runs(store, *run_ids, "other", "loose")
    for c in range(cells):  # added cell-major; listed trial-major
        for t in range(trials):
            store.add_campaign_run(CampaignRunRecord("c1", c, t, f"r-c{c}-s{t}"))
    store.add_campaign_run(CampaignRunRecord("c2", 0, 0, "other"))
    assert _links(store, "c1") == [(0, 0, "r-c0-s0"), (1, 0, "r-c1-s0"), (2, 0, "r-c2-s0"),
                                   (0, 1, "r-c0-s1"), (1, 1, "r-c1-s1"), (2, 1, "r-c2-s1")]
    assert _links(store, "c2") == [(0, 0, "other")]
    assert store.campaign_of_run("r-c2-s1") == CampaignRunRecord("c1", 2, 1, "r-c2-s1")
    assert store.campaign_of_run("other") == CampaignRunRecord("c2", 0, 0, "other")
    assert store.campaign_of_run("loose") is None  # a run in no campaign
    assert store.campaign_of_run("ghost") is None  # no such run
    # trial numbers are the seeds' offsets, not positions: gaps are kept as they are
    store.create_run(rec.run("late", created_at=1.0))
    store.add_campaign_run(CampaignRunRecord("c2", 4, 29, "late"))
    assert _links(store, "c2") == [(0, 0, "other"), (4, 29, "late")]


def test_add_campaign_run_refuses_and_writes_nothing(store: Store) -> None:
    store.create_campaign(rec.campaign("c1"))
    store.create_campaign(rec.campaign("c2", created_at=60.0))
    _runs(store, "r1", "r2", "r3", "r4")
    store.add_campaign_run(CampaignRunRecord("c1", 0, 0, "r1"))
    store.add_campaign_run(CampaignRunRecord("c2", 1, 2, "r4"))
    with pytest.raises(StoreError, match="unknown campaign ghost"):
        store.add_campaign_run(CampaignRunRecord("ghost", 0, 1, "r2"))
    with pytest.raises(StoreError, match="unknown run nope"):
        store.add_campaign_run(CampaignRunRecord("c1", 0, 1, "nope"))
    with pytest.raises(StoreError, match="campaign c1: cell 0 trial 0 already has run r1"):
        store.add_campaign_run(CampaignRunRecord("c1", 0, 0, "r2"))
    with pytest.raises(StoreError, match=r"run r1 already belongs to campaign c1 "
                                         r"\(cell 0 trial 0\)"):
        store.add_campaign_run(CampaignRunRecord("c1", 1, 0, "r1"))  # another slot
    with pytest.raises(StoreError, match=r"run r4 already belongs to campaign c2 "
                                         r"\(cell 1 trial 2\)"):
        store.add_campaign_run(CampaignRunRecord("c1", 1, 2, "r4"))  # another campaign
    with pytest.raises(StoreError, match="already has run r1"):
        store.add_campaign_run(CampaignRunRecord("c1", 0, 0, "r1"))  # the same link again
    for cell, trial in ((-1, 0), (0, -1)):
        with pytest.raises(StoreError, match="cell and trial start at 0"):
            store.add_campaign_run(CampaignRunRecord("c1", cell, trial, "r3"))
    assert _links(store, "c1") == [(0, 0, "r1")] and _links(store, "c2") == [(1, 2, "r4")]
    assert [store.campaign_of_run(r) for r in ("r2", "r3", "nope")] == [None, None, None]
    store.add_campaign_run(CampaignRunRecord("c1", 0, 1, "r2"))  # a right one still works
    assert _links(store, "c1") == [(0, 0, "r1"), (0, 1, "r2")]


def test_unknown_campaign_raises_on_list_and_delete(store: Store) -> None:
    with pytest.raises(StoreError, match="unknown campaign ghost"):
        store.list_campaign_runs("ghost")
    with pytest.raises(StoreError, match="unknown campaign ghost"):
        store.delete_campaign("ghost")


def test_add_campaign_run_is_atomic_under_concurrent_callers(store: Store) -> None:
    """Eight threads race for one slot, then eight for one run: one wins each race."""
    store.create_campaign(rec.campaign("c1"))
    racers = 8
    _runs(store, *(f"r{k}" for k in range(racers)), "shared")

    def race(records: list[CampaignRunRecord]) -> list[str]:
        barrier = threading.Barrier(len(records))
        outcomes: list[str] = []

        def add(record: CampaignRunRecord) -> None:
            barrier.wait()
            try:
                store.add_campaign_run(record)
                outcomes.append("ok")
            except StoreError as exc:
                outcomes.append(str(exc))

        threads = [threading.Thread(target=add, args=(r,)) for r in records]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        return outcomes

    same_slot = race([CampaignRunRecord("c1", 0, 0, f"r{k}") for k in range(racers)])
    assert same_slot.count("ok") == 1
    assert all("cell 0 trial 0 already has run" in o for o in same_slot if o != "ok")
    (winner,) = _links(store, "c1")
    assert winner[:2] == (0, 0)
    same_run = race([CampaignRunRecord("c1", 1, k, "shared") for k in range(racers)])
    assert same_run.count("ok") == 1
    assert all("run shared already belongs to campaign c1" in o for o in same_run if o != "ok")
    assert len(store.list_campaign_runs("c1")) == 2
    link = store.campaign_of_run("shared")
    assert link is not None and (link.campaign_id, link.cell) == ("c1", 1)


def test_delete_run_removes_its_campaign_link(store: Store) -> None:
    store.create_campaign(rec.campaign("c1"))
    _runs(store, "r1", "r2")
    rec.commit(store, "r1", 0)
    store.add_campaign_run(CampaignRunRecord("c1", 0, 0, "r1"))
    store.add_campaign_run(CampaignRunRecord("c1", 1, 0, "r2"))
    store.delete_run("r1")
    assert _links(store, "c1") == [(1, 0, "r2")]
    assert store.campaign_of_run("r1") is None
    assert store.get_campaign("c1") == rec.campaign("c1")  # the campaign stays
    # the (cell, trial) is free again: evolved anew under a new id, or the same one
    store.create_run(rec.run("r1-again"))
    store.add_campaign_run(CampaignRunRecord("c1", 0, 0, "r1-again"))
    store.delete_run("r1-again")
    store.create_run(rec.run("r1"))
    store.add_campaign_run(CampaignRunRecord("c1", 0, 0, "r1"))
    assert _links(store, "c1") == [(0, 0, "r1"), (1, 0, "r2")]
    assert store.list_generations("r1") == []  # a fresh history


def test_delete_campaign_keeps_its_runs(store: Store) -> None:
    store.create_campaign(rec.campaign("c1"))
    store.create_campaign(rec.campaign("c2", created_at=60.0))
    _runs(store, "r1", "r2", "r3")
    for g in range(2):
        rec.commit(store, "r1", g)
    store.add_campaign_run(CampaignRunRecord("c1", 0, 0, "r1"))
    store.add_campaign_run(CampaignRunRecord("c1", 0, 1, "r2"))
    store.add_campaign_run(CampaignRunRecord("c2", 0, 0, "r3"))
    kept = (store.list_runs(), store.list_generations("r1"), store.list_individuals("r1", 1))
    store.delete_campaign("c1")
    with pytest.raises(StoreError, match="unknown campaign c1"):
        store.get_campaign("c1")
    with pytest.raises(StoreError, match="unknown campaign c1"):
        store.list_campaign_runs("c1")
    assert [c.campaign_id for c in store.list_campaigns()] == ["c2"]
    assert (store.list_runs(), store.list_generations("r1"),
            store.list_individuals("r1", 1)) == kept
    assert store.get_run("r1").generations_done == 2
    assert [store.campaign_of_run(r) for r in ("r1", "r2")] == [None, None]
    assert _links(store, "c2") == [(0, 0, "r3")]  # another campaign's links stay
    with pytest.raises(StoreError, match="unknown campaign c1"):
        store.delete_campaign("c1")
    # the id is free again, with no runs; the old runs may join a campaign again
    store.create_campaign(rec.campaign("c1", created_at=70.0))
    assert store.list_campaign_runs("c1") == []
    store.add_campaign_run(CampaignRunRecord("c1", 5, 0, "r1"))
    store.add_campaign_run(CampaignRunRecord("c2", 0, 1, "r2"))
    assert _links(store, "c1") == [(5, 0, "r1")]
    assert _links(store, "c2") == [(0, 0, "r3"), (0, 1, "r2")]


def test_stored_campaigns_are_detached_from_callers(store: Store) -> None:
    made = rec.campaign("c1")
    store.create_campaign(made)
    made.config["base"]["population"] = 0
    made.config["floats"].clear()
    read = store.get_campaign("c1")
    read.config["factors"]["environment"].append("intermittent")
    store.list_campaigns()[0].config["trials"] = 99
    again = store.get_campaign("c1")
    assert again == rec.campaign("c1")
    assert again.config["base"]["population"] == 4 and len(again.config["floats"]) == 5
