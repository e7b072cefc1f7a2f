"""Which store errors are operational faults, worth waiting out, and which are not.

An operational fault is the database's condition, not the request's: SQLite locked by
another writer past the busy timeout, its disk full or failing, a PostgreSQL server
restarting or out of reach. The same write succeeds once the condition is gone, so a
run must wait for it rather than fail (services/coordinator/_storefaults.py does).
Anything else — a :class:`StoreError` (a generation out of order, an unknown run), a
constraint the database refused, an SQL or schema error — would fail again: it is not
transient.
"""

from __future__ import annotations

import sqlite3

from sqlalchemy import exc as sa

__all__ = ["TRANSIENT_SQLITE_CODES", "transient"]

# SQLite's primary result codes that name a condition of the database, not of the
# statement (https://sqlite.org/rescode.html); an extended code's low byte is its primary
TRANSIENT_SQLITE_CODES = {
    5: "SQLITE_BUSY",  # another connection holds the lock (past the busy timeout)
    6: "SQLITE_LOCKED",  # a table locked by another connection of the same cache
    7: "SQLITE_NOMEM",
    9: "SQLITE_INTERRUPT",
    10: "SQLITE_IOERR",  # "disk I/O error": a failing or vanished disk, a full one at times
    13: "SQLITE_FULL",  # "database or disk is full"
    14: "SQLITE_CANTOPEN",  # "unable to open database file": e.g. its folder unmounted
    15: "SQLITE_PROTOCOL",  # a lock protocol race between processes
}
# the same conditions by message, for an error that carries no code (raised by Python)
_TRANSIENT_SQLITE_MESSAGES = ("database is locked", "database table is locked", "out of memory",
                              "interrupted", "disk i/o error", "database or disk is full",
                              "unable to open database file", "locking protocol")


def transient(exc: BaseException) -> bool:
    """Whether `exc`, raised by a store call, is an operational fault that goes away.

    - SQLAlchemy's ``OperationalError`` around a SQLite error: by SQLite's result code
      (:data:`TRANSIENT_SQLITE_CODES`); SQLite reports SQL and schema errors ("no such
      table") as ``OperationalError`` too, with the generic code, and those are not;
    - around any other driver's error (PostgreSQL's psycopg): always. Those drivers keep
      ``OperationalError`` for the server's condition (a lost connection, a shutdown, a
      full disk, a deadlock or serialization failure) and raise ``ProgrammingError``
      and ``IntegrityError`` for the request's;
    - any DBAPI error SQLAlchemy recognised as a lost connection
      (``connection_invalidated``), and a connection pool that had none free in time;
    - a bare ``sqlite3.OperationalError``, by its code as above.
    """
    if isinstance(exc, sa.DBAPIError):
        if exc.connection_invalidated:
            return True
        if not isinstance(exc, sa.OperationalError):
            return False
        orig = exc.orig
        return _sqlite_transient(orig) if isinstance(orig, sqlite3.Error) else True
    if isinstance(exc, sa.TimeoutError):
        return True
    if isinstance(exc, sqlite3.OperationalError):
        return _sqlite_transient(exc)
    return False


def _sqlite_transient(err: sqlite3.Error) -> bool:
    code = getattr(err, "sqlite_errorcode", None)
    if isinstance(code, int):
        return code & 0xFF in TRANSIENT_SQLITE_CODES
    return str(err).lower().startswith(_TRANSIENT_SQLITE_MESSAGES)
