"""A throwaway PostgreSQL server for the tests: Debian's binaries, a data directory in /tmp,
a free loopback port, no fsync; stopped and removed at the end.

PLUMEFORGE_TEST_POSTGRES_URL (a database the tests may wipe) is used instead when set.
initdb refuses to run as root, so under root the server runs as the `postgres` user that
Debian's package creates. `make test` installs the package when it is missing.
"""

from __future__ import annotations

import glob
import os
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from tests.api.stack import free_port

__all__ = ["postgres_bin", "postgres_server"]


def postgres_bin() -> Path:
    """The newest installed server's bin directory (Debian: /usr/lib/postgresql/N/bin)."""
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/postgres"),
                   key=lambda p: int(Path(p).parts[-3]))
    path = Path(found[-1]).parent if found else None
    if path is None and shutil.which("initdb"):
        path = Path(shutil.which("initdb") or "").resolve().parent
    if path is None:
        pytest.fail("PostgreSQL's server is not installed: `make test` installs it "
                    "(apt-get install postgresql), or set PLUMEFORGE_TEST_POSTGRES_URL")
    return path


def _as_server_user(args: list[str]) -> list[str]:
    return ["runuser", "-u", "postgres", "--", *args] if os.geteuid() == 0 else args


@contextmanager
def postgres_server() -> Iterator[str]:
    """Yield the SQLAlchemy URL of a fresh server's `postgres` database."""
    given = os.environ.get("PLUMEFORGE_TEST_POSTGRES_URL")
    if given:
        yield given
        return
    bindir = postgres_bin()
    root = Path(tempfile.mkdtemp(prefix="plumeforge-pg-"))
    data, port = root / "data", free_port()
    if os.geteuid() == 0:
        shutil.chown(root, "postgres", "postgres")

    def run(*args: str) -> None:
        done = subprocess.run(_as_server_user([str(bindir / args[0]), *args[1:]]),
                              capture_output=True, text=True, timeout=120)
        if done.returncode:
            raise RuntimeError(f"{args[0]} failed:\n{done.stdout}\n{done.stderr}")

    try:
        run("initdb", "-D", str(data), "-A", "trust", "-U", "postgres", "-E", "UTF8",
            "--no-sync", "--no-instructions")
        options = (f"-p {port} -c listen_addresses=127.0.0.1 -k {root} -c fsync=off "
                   "-c synchronous_commit=off -c full_page_writes=off")
        run("pg_ctl", "-D", str(data), "-l", str(root / "server.log"), "-o", options,
            "-w", "-t", "60", "start")
        try:
            yield f"postgresql+psycopg://postgres@127.0.0.1:{port}/postgres"
        finally:
            run("pg_ctl", "-D", str(data), "-m", "immediate", "-w", "stop")
    finally:
        shutil.rmtree(root, ignore_errors=True)
