"""A whole `plumeforge up` run on a real PostgreSQL server (tests/postgres.py), through Zenoh
and a worker process, gives the numbers the same run gives on a SQLite file (there on the
in-process stack: the transport is known not to change a number,
tests/services/test_service_determinism.py): the store's backend changes where a
population is kept, never what it is."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import sqlalchemy as sa

from tests.api.inprocess import inprocess_stack
from tests.api.stack import experiment, running_stack, wait_run

STATS = ("generation", "best_fitness", "mean_fitness", "median_fitness", "mean_size",
         "best_size", "evaluations")


def _database(url: str, name: str) -> str:
    """A fresh, empty database `name` on the server of `url`."""
    engine = sa.create_engine(url, isolation_level="AUTOCOMMIT")
    with engine.connect() as conn:
        conn.exec_driver_sql(f"DROP DATABASE IF EXISTS {name} WITH (FORCE)")
        conn.exec_driver_sql(f"CREATE DATABASE {name}")
    engine.dispose()
    return sa.make_url(url).set(database=name).render_as_string(hide_password=False)


def _run(c: Any) -> dict[str, Any]:
    """Submit the run on client `c`, wait for its end; what it found."""
    r = c.post("/api/runs", json=experiment(name="backend", seed=11, generations=3))
    assert r.status_code == 201, r.text
    rid = r.json()["run_id"]
    run = wait_run(c, rid)
    assert run["status"] == "finished", run
    gens = c.get(f"/api/runs/{rid}/generations").json()
    best = c.get(f"/api/runs/{rid}/best").json()
    (validation,) = c.get(f"/api/runs/{rid}/validations").json()["stored"]
    return {"run_id": rid,
            "generations": [{k: g[k] for k in STATS} for g in gens],
            "best": (best["generation"], best["index"], best["fitness"], best["genome"]),
            "validation": (validation["generation"], validation["success_rate"],
                           validation["durations_s"])}


@pytest.mark.slow
def test_a_whole_up_run_on_postgresql_equals_the_same_run_on_sqlite(
        tmp_path: Path, postgres_url: str) -> None:
    pg_url = _database(postgres_url, "plumeforge_up")
    with running_stack(tmp_path, db=pg_url) as stack, stack.client() as c:
        on_pg = _run(c)
    with inprocess_stack(tmp_path / "sqlite.db") as stack, stack.client() as c:
        on_sqlite = _run(c)
    assert len(on_pg["generations"]) == 3
    assert {k: v for k, v in on_pg.items() if k != "run_id"} == {
        k: v for k, v in on_sqlite.items() if k != "run_id"}
    # and the population really is in PostgreSQL, migrated to the newest schema
    engine = sa.create_engine(pg_url)
    with engine.connect() as conn:
        assert conn.execute(sa.text("SELECT count(*) FROM generations WHERE run_id = :r"),
                            {"r": on_pg["run_id"]}).scalar() == 3
        assert conn.execute(sa.text("SELECT count(*) FROM individuals WHERE run_id = :r"),
                            {"r": on_pg["run_id"]}).scalar() == sum(
            g["evaluations"] for g in on_pg["generations"])
        assert conn.execute(sa.text("SELECT version_num FROM alembic_version")).scalar() \
            == "0003"
    engine.dispose()
