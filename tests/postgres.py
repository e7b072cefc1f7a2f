"""A throwaway PostgreSQL server for the tests: Debian's binaries, a data directory in /tmp,
a free loopback port, no fsync; stopped and removed at the end.

PLUMEFORGE_TEST_POSTGRES_URL (a database the tests may wipe) is used instead when set.
initdb refuses to run as root, so under root the server runs as the `postgres` user that
Debian's package creates. `make test` installs the package when it is missing.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

import pytest

from plumeforge.postgres import PostgresError, postgres_bin, temp_postgres

__all__ = ["postgres_server"]


@contextmanager
def postgres_server() -> Iterator[str]:
    """Yield the SQLAlchemy URL of a fresh server's `postgres` database (plumeforge.postgres),
    or PLUMEFORGE_TEST_POSTGRES_URL's."""
    given = os.environ.get("PLUMEFORGE_TEST_POSTGRES_URL")
    if given:
        yield given
        return
    try:
        postgres_bin()
    except PostgresError:
        pytest.fail("PostgreSQL's server is not installed: `make test` installs it "
                    "(apt-get install postgresql), or set PLUMEFORGE_TEST_POSTGRES_URL")
    with temp_postgres() as url:
        yield url
