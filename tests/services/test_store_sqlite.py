"""SQLite-specific store behaviour: WAL, migrations, crashes, reopening, a second reader,
and a database written by older code (tests/fixtures/legacy/)."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
import zlib
from pathlib import Path

import numpy as np
import pytest
import sqlalchemy as sa
from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext

from common.config import ExperimentConfig
from common.evolution import generation_stats, genome_of_payload, method_of
from services.store import (
    CampaignRunRecord,
    GenerationRecord,
    IndividualRecord,
    MemoryStore,
    RequestedValidationRecord,
    RunRecord,
    SQLAlchemyStore,
    StoreError,
    open_store,
)
from services.store._migrate import alembic_config, current_revision, head_revision
from services.store._models import Base
from tests.services import store_records as rec

ROOT = Path(__file__).resolve().parents[2]


_TABLES_0001 = {"runs", "generations", "individuals", "jobs", "workers", "trajectories",
                "validations"}
_TABLES_0002 = {"campaigns", "campaign_runs"}
_TABLES_0003 = {"requested_validations"}


def _sqlite(path: Path) -> SQLAlchemyStore:
    return SQLAlchemyStore(f"sqlite:///{path}")


def _child(code: str, *args: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-c", code, *args], cwd=ROOT, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def test_wal_and_pragmas_on_every_connection(tmp_path: Path) -> None:
    store = _sqlite(tmp_path / "s.db")
    store.create_run(rec.run("r1"))
    with store.engine.connect() as conn:
        pragma = {name: conn.exec_driver_sql(f"PRAGMA {name}").scalar()
                  for name in ("journal_mode", "synchronous", "foreign_keys", "busy_timeout")}
    assert pragma == {"journal_mode": "wal", "synchronous": 1, "foreign_keys": 1,
                      "busy_timeout": 30000}
    assert (tmp_path / "s.db-wal").exists()
    store.close()
    raw = sqlite3.connect(tmp_path / "s.db")  # WAL is persistent in the file itself
    assert raw.execute("PRAGMA journal_mode").fetchone() == ("wal",)
    raw.close()


def test_migrated_schema_matches_the_models(tmp_path: Path) -> None:
    store = _sqlite(tmp_path / "s.db")
    with store.engine.connect() as conn:
        assert compare_metadata(MigrationContext.configure(conn), Base.metadata) == []
        tables = set(sa.inspect(conn).get_table_names())
    assert tables == {"alembic_version", *_TABLES_0001, *_TABLES_0002, *_TABLES_0003}
    assert current_revision(store.engine) == head_revision() == "0003"
    # the comparison is not blind: a column the migration lacks is reported
    extended = sa.MetaData()
    for table in Base.metadata.tables.values():
        table.to_metadata(extended)
    sa.Table("runs", extended, sa.Column("priority", sa.Integer()), extend_existing=True)
    with store.engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), extended)
    assert [(d[0], d[3].name) for d in diff] == [("add_column", "priority")]


def test_downgrade_and_upgrade_again(tmp_path: Path) -> None:
    store = _sqlite(tmp_path / "s.db")
    cfg = alembic_config()
    with store.engine.begin() as conn:
        cfg.attributes["connection"] = conn
        command.downgrade(cfg, "base")
    assert set(sa.inspect(store.engine).get_table_names()) == {"alembic_version"}
    store.close()
    again = _sqlite(tmp_path / "s.db")  # opening upgrades to head
    again.create_run(rec.run("r1"))
    assert again.get_run("r1").run_id == "r1"


def _database_at(path: Path, revision: str) -> sa.Engine:
    """A SQLite file migrated to `revision` only, as the code of that revision left it."""
    engine = sa.create_engine(f"sqlite:///{path}")
    cfg = alembic_config()
    with engine.begin() as conn:
        cfg.attributes["connection"] = conn
        command.upgrade(cfg, revision)
    return engine


def _insert_old_run(conn: sa.Connection, run: RunRecord) -> None:
    """A run as the stores before revision 0003 wrote it: no tags column."""
    row = {**dataclasses.asdict(run), "experiment": json.dumps(run.experiment)}
    del row["tags"]
    conn.execute(sa.text(f"INSERT INTO runs ({', '.join(row)}) "
                         f"VALUES ({', '.join(':' + k for k in row)})"), [row])


def test_a_database_at_revision_0001_is_upgraded_on_open(tmp_path: Path) -> None:
    path = tmp_path / "old.db"
    engine = _database_at(path, "0001")
    paused = dataclasses.replace(rec.run("r1"), status="paused", message="user",
                                 generations_done=3, engine_state=rec.state(2),
                                 best_fitness=8.0)
    with engine.begin() as conn:  # the run as the store of revision 0001 wrote it
        _insert_old_run(conn, paused)
    assert current_revision(engine) == "0001"
    assert set(sa.inspect(engine).get_table_names()) == {"alembic_version", *_TABLES_0001}
    engine.dispose()

    store = open_store(path)
    assert isinstance(store, SQLAlchemyStore)
    assert current_revision(store.engine) == head_revision()
    with store.engine.connect() as conn:  # the upgraded schema is the fresh one
        assert compare_metadata(MigrationContext.configure(conn), Base.metadata) == []
    assert store.get_run("r1") == paused and store.list_runs() == [paused]
    assert store.list_campaigns() == [] and store.campaign_of_run("r1") is None
    store.create_campaign(rec.campaign("c1"))
    store.add_campaign_run(CampaignRunRecord("c1", 1, 0, "r1"))
    with pytest.raises(StoreError, match="already has run r1"):
        store.add_campaign_run(CampaignRunRecord("c1", 1, 0, "r1"))
    store.close()
    again = open_store(path)  # at head now: opened as it is
    assert again.get_campaign("c1") == rec.campaign("c1")
    assert again.list_campaign_runs("c1") == [CampaignRunRecord("c1", 1, 0, "r1")]
    assert again.get_run("r1") == paused
    again.close()


def test_a_database_at_revision_0002_gets_empty_tags_and_requested_validations(
        tmp_path: Path) -> None:
    path = tmp_path / "old.db"
    engine = _database_at(path, "0002")
    with engine.begin() as conn:
        _insert_old_run(conn, rec.run("r1"))
    engine.dispose()
    store = open_store(path)
    assert isinstance(store, SQLAlchemyStore)
    assert store.get_run("r1") == rec.run("r1") and store.get_run("r1").tags == []
    assert store.list_requested_validations() == []
    store.set_run_tags("r1", ["baseline", "g1"])
    store.put_requested_validation(RequestedValidationRecord(
        "v1", "r1", {"instances": 3}, "best of generation 0", "running", 5.0))
    store.close()
    again = open_store(path)
    assert again.get_run("r1").tags == ["baseline", "g1"]
    assert [v.validation_id for v in again.list_requested_validations("r1")] == ["v1"]
    cfg = alembic_config()  # and back: 0002 has neither
    assert isinstance(again, SQLAlchemyStore)
    with again.engine.begin() as conn:
        cfg.attributes["connection"] = conn
        command.downgrade(cfg, "0002")
    assert "requested_validations" not in sa.inspect(again.engine).get_table_names()
    assert "tags" not in {c["name"] for c in sa.inspect(again.engine).get_columns("runs")}
    again.close()


def test_downgrade_to_0001_drops_only_the_campaign_tables(tmp_path: Path) -> None:
    store = _sqlite(tmp_path / "s.db")
    store.create_run(rec.run("r1"))
    rec.commit(store, "r1", 0)
    store.create_campaign(rec.campaign("c1"))
    store.add_campaign_run(CampaignRunRecord("c1", 0, 0, "r1"))
    cfg = alembic_config()
    with store.engine.begin() as conn:
        cfg.attributes["connection"] = conn
        command.downgrade(cfg, "0001")
    assert set(sa.inspect(store.engine).get_table_names()) == {"alembic_version",
                                                                 *_TABLES_0001}
    assert current_revision(store.engine) == "0001"
    store.close()
    again = _sqlite(tmp_path / "s.db")  # upgraded to head again, with empty campaigns
    assert again.list_campaigns() == [] and again.campaign_of_run("r1") is None
    assert again.get_run("r1").generations_done == 1
    assert again.list_individuals("r1", 0) == rec.individuals("r1", 0)


def test_the_database_itself_refuses_bad_campaign_links(tmp_path: Path) -> None:
    """The keys back the store's checks (another writer could skip them): a second run
    for a slot, a run in two slots, a link to an unknown campaign or run."""
    store = _sqlite(tmp_path / "s.db")
    for run_id in ("r1", "r2"):
        store.create_run(rec.run(run_id))
    store.create_campaign(rec.campaign("c1"))
    store.add_campaign_run(CampaignRunRecord("c1", 0, 0, "r1"))
    for values in ("'c1', 0, 0, 'r2'", "'c1', 0, 1, 'r1'", "'ghost', 0, 1, 'r2'",
                   "'c1', 0, 1, 'ghost'"):
        with pytest.raises(sa.exc.IntegrityError), store.engine.begin() as conn:
            conn.execute(sa.text(f"INSERT INTO campaign_runs VALUES ({values})"))
    assert store.list_campaign_runs("c1") == [CampaignRunRecord("c1", 0, 0, "r1")]


def test_open_store_forms(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assert isinstance(open_store("memory"), MemoryStore)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # migrations are found from any working directory
    store = open_store("data/runs.db")
    assert isinstance(store, SQLAlchemyStore)
    assert store.url == f"sqlite:///{elsewhere / 'data' / 'runs.db'}"
    store.create_run(rec.run("r1"))
    store.close()
    monkeypatch.chdir(tmp_path)
    assert open_store(elsewhere / "data" / "runs.db").get_run("r1").seed == 12345
    url_store = open_store("sqlite://")  # in-memory SQLite through a URL
    url_store.create_run(rec.run("m"))
    assert [r.run_id for r in url_store.list_runs()] == ["m"]


def test_reopening_sees_everything(tmp_path: Path) -> None:
    store = _sqlite(tmp_path / "s.db")
    store.create_run(rec.run("r1"))
    for g in range(3):
        store.commit_generation(rec.generation("r1", g), rec.individuals("r1", g, 7),
                                rec.state(g), [rec.trajectory("r1", g)[0]])
    store.set_run_status("r1", "paused", "user")
    seen = (store.get_run("r1"), store.list_generations("r1"),
            [store.list_individuals("r1", g) for g in range(3)], store.list_trajectories("r1"))
    store.close()
    again = _sqlite(tmp_path / "s.db")
    assert (again.get_run("r1"), again.list_generations("r1"),
            [again.list_individuals("r1", g) for g in range(3)],
            again.list_trajectories("r1")) == seen
    rec.commit(again, "r1", 3)  # and it continues where it was
    assert again.get_run("r1").generations_done == 4


def test_exception_inside_the_transaction_leaves_the_previous_state(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    store = _sqlite(tmp_path / "s.db")
    store.create_run(rec.run("r1"))
    rec.commit(store, "r1", 0)
    before = store.get_run("r1")

    def crash(self: SQLAlchemyStore, *_: object) -> None:
        raise OSError("disk pulled out after the individuals were inserted")

    monkeypatch.setattr(SQLAlchemyStore, "_write_trajectories", crash)
    with pytest.raises(OSError, match="disk pulled out"):
        store.commit_generation(rec.generation("r1", 1), rec.individuals("r1", 1, 50),
                                b"new state", [rec.trajectory("r1", 1)[0]])
    assert store.get_run("r1") == before
    assert len(store.list_generations("r1")) == 1 and store.list_individuals("r1", 1) == []
    monkeypatch.undo()
    rec.commit(store, "r1", 1)
    assert store.get_run("r1").generations_done == 2


_KILLED_WRITER = """
import sys, time
from services.store import SQLAlchemyStore
from tests.services import store_records as rec
store = SQLAlchemyStore("sqlite:///" + sys.argv[1])
store.create_run(rec.run("r1"))
for g in range(3):
    rec.commit(store, "r1", g, n=200)
def hang(self, session, trajectories):
    session.flush()
    print("INSIDE", flush=True)
    time.sleep(60)
SQLAlchemyStore._write_trajectories = hang
rec.commit(store, "r1", 3, n=200)
"""


def test_kill_9_mid_commit_keeps_the_committed_generations(tmp_path: Path) -> None:
    path = tmp_path / "s.db"
    child = _child(_KILLED_WRITER, str(path))
    assert child.stdout is not None
    line = child.stdout.readline()
    assert line == "INSIDE\n", child.communicate()[1]
    os.kill(child.pid, signal.SIGKILL)  # generation 3 is written but not committed
    child.wait(10)
    raw = sqlite3.connect(path)
    assert raw.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    raw.close()
    store = _sqlite(path)
    run = store.get_run("r1")
    assert (run.generations_done, run.engine_state) == (3, rec.state(2))
    assert [g.generation for g in store.list_generations("r1")] == [0, 1, 2]
    assert [len(store.list_individuals("r1", g)) for g in range(4)] == [200, 200, 200, 0]
    rec.commit(store, "r1", 3)
    assert store.get_run("r1").generations_done == 4


_READER = """
import json, sys
from services.store import SQLAlchemyStore, StoreError
store = SQLAlchemyStore("sqlite:///" + sys.argv[1])
print("READY", flush=True)
seen, errors, reads = [], [], 0
while True:
    run = store.get_run("r1")
    gens = store.list_generations("r1")
    reads += 1
    if len(gens) < run.generations_done:
        errors.append(f"{len(gens)} generations but {run.generations_done} done")
    if gens and len(store.list_individuals("r1", gens[-1].generation)) != 100:
        errors.append(f"generation {gens[-1].generation} partly visible")
    if not seen or seen[-1] != run.generations_done:
        seen.append(run.generations_done)
    if run.status == "finished":
        break
print(json.dumps({"seen": seen, "errors": errors, "reads": reads}))
"""


def test_a_second_process_reads_while_the_first_writes(tmp_path: Path) -> None:
    path = tmp_path / "s.db"
    store = _sqlite(path)
    store.create_run(rec.run("r1"))
    reader = _child(_READER, str(path))
    assert reader.stdout is not None
    assert reader.stdout.readline() == "READY\n", reader.communicate()[1]
    for g in range(15):
        rec.commit(store, "r1", g, n=100)
        time.sleep(0.02)
    store.set_run_status("r1", "finished")
    out, err = reader.communicate(timeout=30)
    assert reader.returncode == 0, err
    result = json.loads(out)
    assert result["errors"] == []
    assert result["seen"] == sorted(result["seen"]) and result["seen"][-1] == 15
    assert len(result["seen"]) >= 3  # it saw the run progress, not just the end


def test_integrity_error_becomes_store_error(tmp_path: Path) -> None:
    store = _sqlite(tmp_path / "s.db")
    store.create_run(rec.run("r1"))
    with store.engine.begin() as conn:  # a generation row the run does not know about
        conn.execute(sa.text("INSERT INTO generations VALUES "
                             "('r1', 0, 1, 1, 1, 1, 1, 1, 1, 1, '{}')"))
    with pytest.raises(StoreError, match="rejected by the database"):
        rec.commit(store, "r1", 0)
    assert store.get_run("r1").generations_done == 0


def test_a_database_written_by_older_code_reads_the_same(tmp_path: Path) -> None:
    """Run r1 of tests/fixtures/legacy/bdf348d.db: the factories' records (edge floats,
    nested JSON) as the store of bdf348d wrote them, its JSON columns by json.dumps."""
    path = rec.legacy_database(tmp_path)
    raw = sqlite3.connect(path)
    (text,) = raw.execute("SELECT payload FROM individuals WHERE run_id = 'r1' "
                          "AND generation = 0 AND \"index\" = 0").fetchone()
    raw.close()
    assert text.startswith('{"sym": [0, 0, 3], "par": [[0.0, null]')  # json.dumps' spacing
    store = _sqlite(path)
    assert current_revision(store.engine) == head_revision()
    assert store.list_campaigns() == [] and store.campaign_of_run("r1") is None
    run = store.get_run("r1")
    assert run == dataclasses.replace(rec.run("r1"), status="paused", message="user",
                                      generations_done=3, engine_state=rec.state(2),
                                      best_fitness=8.0, updated_at=run.updated_at)
    assert store.list_generations("r1") == [rec.generation("r1", g) for g in range(3)]
    for g in range(3):
        got = store.list_individuals("r1", g)
        assert got == rec.individuals("r1", g)
        assert [np.float64(i.fitness).tobytes() for i in got] == [
            np.float64(i.fitness).tobytes() for i in rec.individuals("r1", g)]
    assert store.list_trajectories("r1") == [rec.trajectory("r1", 0, steps=5)[0]]
    rec.commit(store, "r1", 3)  # and today's store carries on in it
    store.close()
    again = _sqlite(path)
    assert [len(again.list_individuals("r1", g)) for g in range(4)] == [4, 4, 4, 4]
    assert again.list_individuals("r1", 0) == rec.individuals("r1", 0)


def test_a_run_from_before_format_2_blobs_and_compact_payloads_resumes_exactly(
        tmp_path: Path) -> None:
    """Run bdf348d0g1aa of tests/fixtures/legacy/bdf348d.db: a GSynGP run written by the
    coordinator code of bdf348d (a format-1 blob, {sym, par} payloads), paused after
    3 generations. Today's code reads it and continues as that code did."""
    path = rec.legacy_database(tmp_path)
    nxt = rec.legacy_next()
    run_id = nxt["run_id"]
    store = _sqlite(path)
    run = store.get_run(run_id)
    assert (run.status, run.generations_done) == ("paused", 3)
    blob = run.engine_state
    assert blob is not None and not blob.startswith(b"PK")  # zlib JSON, not an .npz
    assert json.loads(zlib.decompress(blob))["format"] == "plumeforge.gp.state/1"
    stored = [store.list_individuals(run_id, g) for g in range(3)]
    assert [len(s) for s in stored] == [10, 7, 7]
    individuals = [i for s in stored for i in s]
    assert all(set(i.payload) == {"sym", "par"} for i in individuals)  # the matrix form

    engine = method_of(ExperimentConfig.model_validate(run.experiment))
    state = engine.loads(blob)
    assert (state.generation, len(state.population), len(state.pending)) == (3, 10, 7)
    genomes = [genome_of_payload(engine.pset, i.payload) for i in individuals]
    # the blob's survivors are evaluated individuals of the database, with their fitness
    for survivor, fitness in zip(state.population, state.fitness, strict=True):
        assert [i.index for g, i in zip(genomes, individuals, strict=True)
                if g == survivor and i.fitness == fitness], (survivor, fitness)
    # the statistics the old coordinator stored for generation 2 are those of the state
    stats = generation_stats(engine, state, 2, 7, 0.5)
    last = store.list_generations(run_id)[-1]
    assert (last.best_fitness, last.mean_fitness, last.median_fitness, last.mean_size,
            last.best_size, last.extra["diversity"]) == (
        stats.best_fitness, stats.mean_fitness, stats.median_fitness, stats.mean_size,
        stats.best_size, stats.diversity)

    # it resumes as bdf348d's code did: the same asks for generations 3 and 4
    payloads = engine.ask(state)
    assert payloads == nxt["generation_3"]["payloads"]
    fitness = nxt["generation_3"]["fitness"]
    after = engine.tell(state, np.array(fitness))
    assert engine.ask(after) == nxt["generation_4"]["payloads"]
    s = generation_stats(engine, after, 3, len(payloads), 0.5)
    store.commit_generation(
        GenerationRecord(run_id, 3, s.best_fitness, s.mean_fitness, s.median_fitness,
                         s.mean_size, s.best_size, s.evaluations, s.seconds, 2e9,
                         {"diversity": s.diversity}),
        [IndividualRecord(run_id, 3, i, p, f) for i, (p, f) in
         enumerate(zip(payloads, fitness, strict=True))], engine.dumps(after))
    store.close()
    again = _sqlite(path)
    resumed = again.get_run(run_id)
    assert resumed.generations_done == 4 and resumed.engine_state is not None
    assert engine.ask(engine.loads(resumed.engine_state)) == nxt["generation_4"]["payloads"]
    assert [set(i.payload) for i in again.list_individuals(run_id, 3)] == [{"sym", "params"}] * 7
    assert again.list_individuals(run_id, 0) == stored[0]  # the old rows stay as they were
