"""The SQLAlchemy store: SQLite (WAL) by default, any SQLAlchemy URL (PostgreSQL, ...).

Portable SQL, but for two dialect-specific pieces: the SQLite pragmas in
:func:`_sqlite_pragmas`, and the one-statement upsert of SQLite and PostgreSQL
(``_UPSERTS``; other dialects take a portable look-up, UPDATE and INSERT). The
schema comes from alembic (upgraded to head on open), never from
``metadata.create_all``. One writer: the coordinator process; inside it a lock
serialises writes, so SQLite never has to upgrade a reader to a writer under
contention.
"""

from __future__ import annotations

import functools
import math
import os
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, cast

from sqlalchemy import (
    CursorResult,
    Engine,
    Table,
    create_engine,
    delete,
    event,
    insert,
    select,
    update,
)
from sqlalchemy.dialects.postgresql import insert as postgresql_insert
from sqlalchemy.dialects.sqlite import insert as sqlite_insert
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session, defer, sessionmaker

from services.store import _convert as cv
from services.store import _json
from services.store._checks import (
    check_campaign_run,
    check_campaign_status,
    check_generation_batch,
    check_jobs,
    check_requested,
    check_rewind,
    check_status,
    check_tags,
    check_trajectories,
    last_by_key,
    run_best,
    run_in_a_campaign,
    slot_taken,
    wrong_generation,
)
from services.store._interface import (
    CampaignRecord,
    CampaignRunRecord,
    CampaignStatus,
    GenerationRecord,
    IndividualRecord,
    JobRecord,
    RequestedValidationRecord,
    RunRecord,
    RunStatus,
    Store,
    StoreError,
    TrajectoryRecord,
    ValidationRecord,
    WorkerRecord,
)
from services.store._migrate import upgrade_to_head
from services.store._models import (
    CampaignRow,
    CampaignRunRow,
    GenerationRow,
    IndividualRow,
    JobRow,
    RequestedValidationRow,
    RunRow,
    TrajectoryRow,
    ValidationRow,
    WorkerRow,
)

__all__ = ["SQLAlchemyStore"]

BUSY_TIMEOUT_ENV = "PLUMEFORGE_SQLITE_BUSY_TIMEOUT_S"
_BUSY_TIMEOUT_S = 30.0  # how long a SQLite write waits for another writer's lock
_NO_STATE = (defer(RunRow.engine_state, raiseload=True),)  # a run read without its blob
_INDIVIDUALS = cast(Table, IndividualRow.__table__)
_CHUNK = 500  # ids per IN (...) list, well under every backend's parameter limit
_JOBS = cast(Table, JobRow.__table__)
_TRAJECTORIES = cast(Table, TrajectoryRow.__table__)


# the dialects with an upsert; any other URL takes the portable path
_UPSERTS: dict[str, Any] = {"sqlite": sqlite_insert, "postgresql": postgresql_insert}


def _on_conflict_update(insert_of: Any, table: Table) -> Any:
    """`INSERT ... ON CONFLICT (primary key) DO UPDATE SET every other column`, in the
    dialect's own words: one statement where the portable upsert takes a look-up, an UPDATE
    and an INSERT (on PostgreSQL each a round trip to the server)."""
    stmt = insert_of(table)
    key = [c.name for c in table.primary_key.columns]
    return stmt.on_conflict_do_update(index_elements=key, set_={
        c.name: stmt.excluded[c.name] for c in table.columns if c.name not in key})


def busy_timeout_s(given: float | None = None) -> float:
    """The SQLite busy timeout: `given`, else $PLUMEFORGE_SQLITE_BUSY_TIMEOUT_S, else 30 s.
    Past it, a write finds the database locked (an operational fault the run loop waits
    out: services/coordinator/_storefaults.py); tests shorten it."""
    if given is None:
        given = float(os.environ.get(BUSY_TIMEOUT_ENV, _BUSY_TIMEOUT_S))
    if not 0 <= given <= 3600:
        raise ValueError(f"busy timeout {given} s: not within 0..3600")
    return given


def _sqlite_pragmas(busy_ms: int, dbapi_connection: Any, _record: Any) -> None:
    """WAL (readers never block the writer), NORMAL sync (durable at checkpoints), FKs on,
    and how long a write waits for another writer's lock."""
    cur = dbapi_connection.cursor()
    cur.execute("PRAGMA journal_mode=WAL")
    cur.execute("PRAGMA synchronous=NORMAL")
    cur.execute("PRAGMA foreign_keys=ON")
    cur.execute(f"PRAGMA busy_timeout={busy_ms}")
    cur.close()


class SQLAlchemyStore(Store):
    """A :class:`Store` on any SQLAlchemy URL; the schema is migrated to head on open."""

    def __init__(self, url: str, *, echo: bool = False, native_upsert: bool = True,
                 busy_timeout: float | None = None) -> None:
        """`native_upsert=False` takes the portable upsert even on SQLite and PostgreSQL (the
        path of every other dialect; the contract suite runs it on SQLite). `busy_timeout`:
        SQLite's, in seconds (:func:`busy_timeout_s`)."""
        self.url = url
        self._engine: Engine = create_engine(url, echo=echo, json_serializer=_json.dumps)
        if self._engine.dialect.name == "sqlite":
            busy_ms = round(busy_timeout_s(busy_timeout) * 1000)
            event.listen(self._engine, "connect", functools.partial(_sqlite_pragmas, busy_ms))
        upgrade_to_head(self._engine)
        self._sessions = sessionmaker(self._engine, expire_on_commit=False)
        # Every read is one statement, so it needs no transaction around it: outside one,
        # a PostgreSQL read is one round trip instead of three (BEGIN, the query, the
        # ROLLBACK of the pool's reset), each a wait for the server under load.
        self._readers = sessionmaker(self._engine.execution_options(
            isolation_level="AUTOCOMMIT"), expire_on_commit=False)
        self._write_lock = threading.Lock()
        insert_of = _UPSERTS.get(self._engine.dialect.name) if native_upsert else None
        self._upsert = None if insert_of is None else {
            t: _on_conflict_update(insert_of, t) for t in (_JOBS, _TRAJECTORIES)}

    @property
    def engine(self) -> Engine:
        """The SQLAlchemy engine (tests and tools; the coordinator uses the methods)."""
        return self._engine

    @contextmanager
    def _write(self) -> Iterator[Session]:
        """One write transaction: committed on exit, rolled back on any exception."""
        with self._write_lock:
            try:
                with self._sessions.begin() as session:
                    yield session
            except IntegrityError as exc:
                raise StoreError(f"rejected by the database: {exc.orig}") from exc

    def _read(self) -> Session:
        """A session for one read statement (no transaction: see __init__)."""
        return self._readers()

    def _require_runs(self, session: Session, run_ids: set[str]) -> None:
        known = set(session.scalars(select(RunRow.run_id).where(RunRow.run_id.in_(run_ids))))
        missing = sorted(run_ids - known)
        if missing:
            raise StoreError(f"unknown run {', '.join(missing)}")

    def _require_campaign(self, session: Session, campaign_id: str) -> None:
        if session.get(CampaignRow, campaign_id) is None:
            raise StoreError(f"unknown campaign {campaign_id}")

    # runs ---------------------------------------------------------------------------
    def create_run(self, run: RunRecord) -> None:
        check_status(run.status)
        with self._write() as s:
            if s.get(RunRow, run.run_id) is not None:
                raise StoreError(f"run {run.run_id} exists")
            s.execute(insert(RunRow), [cv.run_row(run)])

    def get_run(self, run_id: str, *, with_state: bool = True) -> RunRecord:
        with self._read() as s:
            row = s.get(RunRow, run_id, options=() if with_state else _NO_STATE)
            if row is None:
                raise StoreError(f"unknown run {run_id}")
            return cv.run_of(row, with_state)

    def list_runs(self, status: RunStatus | None = None, *,
                  with_state: bool = True) -> list[RunRecord]:
        q = select(RunRow).order_by(RunRow.created_at, RunRow.run_id)
        if not with_state:
            q = q.options(*_NO_STATE)
        if status is not None:
            q = q.where(RunRow.status == check_status(status))
        with self._read() as s:
            return [cv.run_of(r, with_state) for r in s.scalars(q)]

    def set_run_status(self, run_id: str, status: RunStatus, message: str = "") -> None:
        check_status(status)
        with self._write() as s:
            res = s.execute(update(RunRow).where(RunRow.run_id == run_id)
                            .values(status=status, message=message, updated_at=time.time())
                            .execution_options(synchronize_session=False))
            if cast(CursorResult[Any], res).rowcount != 1:
                raise StoreError(f"unknown run {run_id}")

    def set_run_tags(self, run_id: str, tags: list[str]) -> None:
        tags = check_tags(tags)
        with self._write() as s:
            res = s.execute(update(RunRow).where(RunRow.run_id == run_id).values(tags=tags)
                            .execution_options(synchronize_session=False))
            if cast(CursorResult[Any], res).rowcount != 1:
                raise StoreError(f"unknown run {run_id}")

    def delete_run(self, run_id: str) -> None:
        with self._write() as s:
            if s.get(RunRow, run_id) is None:
                raise StoreError(f"unknown run {run_id}")
            # explicit, child tables first: no reliance on ON DELETE CASCADE being enforced
            for row in (IndividualRow, GenerationRow, TrajectoryRow, ValidationRow,
                        RequestedValidationRow, JobRow, CampaignRunRow):
                s.execute(delete(row).where(row.run_id == run_id)
                          .execution_options(synchronize_session=False))
            s.execute(delete(RunRow).where(RunRow.run_id == run_id)
                      .execution_options(synchronize_session=False))

    # generations ------------------------------------------------------------------
    def commit_generation(self, generation: GenerationRecord,
                          individuals: list[IndividualRecord], engine_state: bytes,
                          trajectories: list[TrajectoryRecord] | None = None,
                          jobs: list[JobRecord] | None = None) -> None:
        """One transaction; the conditional UPDATE of the run comes first and is the guard.

        ``UPDATE runs ... WHERE generations_done = g`` matches no row on a gap
        or a repeat (so nothing is written), and on SQLite it takes the write
        lock before any insert.
        """
        g = generation
        trajectories, jobs = list(trajectories or []), list(jobs or [])
        check_generation_batch(g, individuals, trajectories)
        check_jobs(jobs)
        with self._write() as s:
            res = s.execute(
                update(RunRow)
                .where(RunRow.run_id == g.run_id, RunRow.generations_done == g.generation)
                .values(generations_done=g.generation + 1, engine_state=bytes(engine_state),
                        best_fitness=run_best(g), updated_at=time.time())
                .execution_options(synchronize_session=False))
            if cast(CursorResult[Any], res).rowcount != 1:
                raise self._order_error(s, g)
            s.execute(insert(GenerationRow), [cv.generation_row(g)])
            self._write_individuals(s, individuals)
            self._write_trajectories(s, trajectories)
            self._write_jobs(s, jobs, known_run=g.run_id)

    def rewind_run(self, run_id: str, generation: int, engine_state: bytes) -> int:
        with self._write() as s:
            row = s.get(RunRow, run_id)
            if row is None:
                raise StoreError(f"unknown run {run_id}")
            check_rewind(run_id, generation, row.generations_done)
            previous = s.scalar(select(GenerationRow.best_fitness).where(
                GenerationRow.run_id == run_id, GenerationRow.generation == generation - 1))
            dropped = row.generations_done - generation
            for table in (IndividualRow, TrajectoryRow, JobRow, GenerationRow):  # children first
                s.execute(delete(table).where(table.run_id == run_id,
                                              table.generation >= generation)
                          .execution_options(synchronize_session=False))
            best = None if previous is None or math.isnan(previous) else float(previous)
            s.execute(update(RunRow).where(RunRow.run_id == run_id)
                      .values(generations_done=generation, engine_state=bytes(engine_state),
                              best_fitness=best, updated_at=time.time())
                      .execution_options(synchronize_session=False))
            return dropped

    def _order_error(self, s: Session, g: GenerationRecord) -> StoreError:
        row = s.get(RunRow, g.run_id)
        if row is None:
            return StoreError(f"unknown run {g.run_id}")
        return wrong_generation(g.run_id, g.generation, row.generations_done)

    def _write_individuals(self, s: Session, individuals: list[IndividualRecord]) -> None:
        """One executemany INSERT (Core: no ORM objects, the fast path)."""
        if individuals:
            s.execute(_INDIVIDUALS.insert(), [cv.individual_row(i) for i in individuals])

    def _write_trajectories(self, s: Session, trajectories: list[TrajectoryRecord]) -> None:
        """Replace by (run, generation, kind, index), the primary key."""
        rows = last_by_key(trajectories, lambda t: (t.run_id, t.generation, t.kind, t.index))
        if not rows:
            return
        values = [cv.trajectory_row(t) for t in rows.values()]
        if self._upsert is not None:
            s.execute(self._upsert[_TRAJECTORIES], values)
            return
        for run_id, gen, kind, index in rows:  # portable: delete the old rows, insert the new
            s.execute(delete(TrajectoryRow).where(
                TrajectoryRow.run_id == run_id, TrajectoryRow.generation == gen,
                TrajectoryRow.kind == kind, TrajectoryRow.index == index))
        s.execute(insert(TrajectoryRow), values)

    def list_generations(self, run_id: str, since: int = 0) -> list[GenerationRecord]:
        q = (select(GenerationRow)
             .where(GenerationRow.run_id == run_id, GenerationRow.generation >= since)
             .order_by(GenerationRow.generation))
        with self._read() as s:
            return [cv.generation_of(r) for r in s.scalars(q)]

    def list_individuals(self, run_id: str, generation: int) -> list[IndividualRecord]:
        q = (select(IndividualRow)
             .where(IndividualRow.run_id == run_id, IndividualRow.generation == generation)
             .order_by(IndividualRow.index))
        with self._read() as s:
            return [cv.individual_of(r) for r in s.scalars(q)]

    # trajectories and validations -------------------------------------------------
    def add_trajectories(self, trajectories: list[TrajectoryRecord]) -> None:
        check_trajectories(trajectories)
        if not trajectories:
            return
        with self._write() as s:
            self._require_runs(s, {t.run_id for t in trajectories})
            self._write_trajectories(s, trajectories)

    def list_trajectories(self, run_id: str, generation: int | None = None,
                          kind: str | None = None) -> list[TrajectoryRecord]:
        q = select(TrajectoryRow).where(TrajectoryRow.run_id == run_id)
        if generation is not None:
            q = q.where(TrajectoryRow.generation == generation)
        if kind is not None:
            q = q.where(TrajectoryRow.kind == kind)
        q = q.order_by(TrajectoryRow.generation, TrajectoryRow.kind, TrajectoryRow.index)
        with self._read() as s:
            return [cv.trajectory_of(r) for r in s.scalars(q)]

    def add_validation(self, validation: ValidationRecord) -> None:
        with self._write() as s:
            self._require_runs(s, {validation.run_id})
            s.merge(ValidationRow(**cv.validation_row(validation)))

    def list_validations(self, run_id: str | None = None) -> list[ValidationRecord]:
        q = select(ValidationRow).order_by(ValidationRow.run_id, ValidationRow.generation)
        if run_id is not None:
            q = q.where(ValidationRow.run_id == run_id)
        with self._read() as s:
            return [cv.validation_of(r) for r in s.scalars(q)]

    def put_requested_validation(self, record: RequestedValidationRecord) -> None:
        check_requested(record)
        with self._write() as s:
            self._require_runs(s, {record.run_id})
            s.merge(RequestedValidationRow(**cv.requested_row(record)))

    def list_requested_validations(self, run_id: str | None = None
                                   ) -> list[RequestedValidationRecord]:
        q = select(RequestedValidationRow).order_by(RequestedValidationRow.created_at,
                                                    RequestedValidationRow.validation_id)
        if run_id is not None:
            q = q.where(RequestedValidationRow.run_id == run_id)
        with self._read() as s:
            return [cv.requested_of(r) for r in s.scalars(q)]

    # campaigns --------------------------------------------------------------------
    def create_campaign(self, campaign: CampaignRecord) -> None:
        check_campaign_status(campaign.status)
        with self._write() as s:
            if s.get(CampaignRow, campaign.campaign_id) is not None:
                raise StoreError(f"campaign {campaign.campaign_id} exists")
            s.execute(insert(CampaignRow), [cv.campaign_row(campaign)])

    def get_campaign(self, campaign_id: str) -> CampaignRecord:
        with self._read() as s:
            row = s.get(CampaignRow, campaign_id)
            if row is None:
                raise StoreError(f"unknown campaign {campaign_id}")
            return cv.campaign_of(row)

    def list_campaigns(self, status: CampaignStatus | None = None) -> list[CampaignRecord]:
        q = select(CampaignRow).order_by(CampaignRow.created_at, CampaignRow.campaign_id)
        if status is not None:
            q = q.where(CampaignRow.status == check_campaign_status(status))
        with self._read() as s:
            return [cv.campaign_of(r) for r in s.scalars(q)]

    def set_campaign_status(self, campaign_id: str, status: CampaignStatus,
                            message: str = "") -> None:
        check_campaign_status(status)
        with self._write() as s:
            res = s.execute(update(CampaignRow).where(CampaignRow.campaign_id == campaign_id)
                            .values(status=status, message=message, updated_at=time.time())
                            .execution_options(synchronize_session=False))
            if cast(CursorResult[Any], res).rowcount != 1:
                raise StoreError(f"unknown campaign {campaign_id}")

    def add_campaign_run(self, record: CampaignRunRecord) -> None:
        """The checks and the INSERT in one write transaction, under the write lock.

        The primary key (campaign_id, cell, trial) and the unique run_id refuse
        what the checks could not see (another process writing the same
        database): then "rejected by the database", and nothing is written.
        """
        check_campaign_run(record)
        with self._write() as s:
            self._require_campaign(s, record.campaign_id)
            self._require_runs(s, {record.run_id})
            taken = s.get(CampaignRunRow, (record.campaign_id, record.cell, record.trial))
            if taken is not None:
                raise slot_taken(record, taken.run_id)
            link = s.scalar(select(CampaignRunRow)
                            .where(CampaignRunRow.run_id == record.run_id))
            if link is not None:
                raise run_in_a_campaign(record.run_id, cv.campaign_run_of(link))
            s.execute(insert(CampaignRunRow), [cv.campaign_run_row(record)])

    def list_campaign_runs(self, campaign_id: str) -> list[CampaignRunRecord]:
        q = (select(CampaignRunRow).where(CampaignRunRow.campaign_id == campaign_id)
             .order_by(CampaignRunRow.trial, CampaignRunRow.cell))
        with self._read() as s:
            self._require_campaign(s, campaign_id)
            return [cv.campaign_run_of(r) for r in s.scalars(q)]

    def campaign_of_run(self, run_id: str) -> CampaignRunRecord | None:
        with self._read() as s:
            row = s.scalar(select(CampaignRunRow).where(CampaignRunRow.run_id == run_id))
            return None if row is None else cv.campaign_run_of(row)

    def delete_campaign(self, campaign_id: str) -> None:
        with self._write() as s:
            self._require_campaign(s, campaign_id)
            # the links explicitly, as delete_run does; the runs stay
            s.execute(delete(CampaignRunRow).where(CampaignRunRow.campaign_id == campaign_id)
                      .execution_options(synchronize_session=False))
            s.execute(delete(CampaignRow).where(CampaignRow.campaign_id == campaign_id)
                      .execution_options(synchronize_session=False))

    # jobs and workers -------------------------------------------------------------
    def upsert_jobs(self, jobs: list[JobRecord]) -> None:
        check_jobs(jobs)
        if jobs:
            with self._write() as s:
                self._write_jobs(s, jobs)

    def _write_jobs(self, s: Session, jobs: list[JobRecord], known_run: str | None = None
                    ) -> None:
        """Upsert by job id. `known_run`: a run this transaction has already found (its
        jobs need no look-up)."""
        rows = {k: cv.job_row(j) for k, j in last_by_key(jobs, lambda j: j.job_id).items()}
        if not rows:
            return
        run_ids = {r["run_id"] for r in rows.values()} - {known_run}
        if run_ids:
            self._require_runs(s, run_ids)
        if self._upsert is not None:
            s.execute(self._upsert[_JOBS], list(rows.values()))
            return
        # portable: find which ids exist, bulk UPDATE those, bulk INSERT the rest
        ids = list(rows)
        existing: set[str] = set()
        for i in range(0, len(ids), _CHUNK):
            chunk = ids[i:i + _CHUNK]
            existing.update(s.scalars(select(JobRow.job_id).where(JobRow.job_id.in_(chunk))))
        old = [r for k, r in rows.items() if k in existing]
        new = [r for k, r in rows.items() if k not in existing]
        if old:
            s.execute(update(JobRow), old)
        if new:
            s.execute(insert(JobRow), new)

    def drop_unfinished_jobs(self, run_id: str) -> int:
        with self._write() as s:
            self._require_runs(s, {run_id})
            result = s.execute(delete(JobRow).where(JobRow.run_id == run_id,
                                                    JobRow.state != "done"))
            return int(cast(Any, result).rowcount or 0)

    def list_jobs(self, run_id: str, generation: int | None = None) -> list[JobRecord]:
        q = select(JobRow).where(JobRow.run_id == run_id)
        if generation is not None:
            q = q.where(JobRow.generation == generation)
        with self._read() as s:
            return [cv.job_of(r) for r in s.scalars(q.order_by(JobRow.generation, JobRow.job_id))]

    def upsert_worker(self, worker: WorkerRecord) -> None:
        """UPDATE, or INSERT when no row matched (Core: a tenth of an ORM merge's CPU;
        the coordinator saves every worker every 2 s)."""
        row = cv.worker_row(worker)
        with self._write() as s:
            res = s.execute(update(WorkerRow).where(WorkerRow.worker_id == worker.worker_id)
                            .values({k: v for k, v in row.items() if k != "worker_id"})
                            .execution_options(synchronize_session=False))
            if cast(CursorResult[Any], res).rowcount != 1:
                s.execute(insert(WorkerRow), [row])

    def list_workers(self, live_only: bool = False) -> list[WorkerRecord]:
        q = select(WorkerRow)
        if live_only:
            q = q.where(WorkerRow.left_at.is_(None))
        with self._read() as s:
            rows = s.scalars(q.order_by(WorkerRow.joined_at, WorkerRow.worker_id))
            return [cv.worker_of(r) for r in rows]

    def close_open_workers(self, left_at: float) -> list[str]:
        with self._write() as s:
            open_ids = sorted(s.scalars(select(WorkerRow.worker_id)
                                        .where(WorkerRow.left_at.is_(None))))
            if open_ids:
                s.execute(update(WorkerRow).where(WorkerRow.left_at.is_(None))
                          .values(left_at=left_at)
                          .execution_options(synchronize_session=False))
            return open_ids

    def close(self) -> None:
        """Close every pooled connection (SQLite then checkpoints the WAL)."""
        self._engine.dispose()
