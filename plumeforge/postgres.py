"""A throwaway PostgreSQL server: Debian's initdb and pg_ctl on a data folder in /tmp, a free
loopback port, no fsync, stopped and removed at the end. initdb refuses to run as root, so
under root the server runs as the `postgres` user that Debian's package creates. Used by
`plumeforge bench api --postgres-temp` and by the tests (tests/postgres.py)."""

from __future__ import annotations

import contextlib
import glob
import os
import shutil
import socket
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["PostgresError", "postgres_bin", "temp_postgres"]


class PostgresError(RuntimeError):
    """No server installed, or initdb / pg_ctl failed (their output in the message)."""


def postgres_bin() -> Path:
    """The newest installed server's bin folder (Debian: /usr/lib/postgresql/N/bin)."""
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"),
                   key=lambda p: int(Path(p).parts[-3]))
    initdb = found[-1] if found else shutil.which("initdb")
    if not initdb:
        raise PostgresError("PostgreSQL's server is not installed (apt-get install postgresql)")
    return Path(initdb).resolve().parent


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextlib.contextmanager
def temp_postgres() -> Iterator[str]:
    """Start a server; yield the SQLAlchemy URL of its `postgres` database."""
    bindir = postgres_bin()
    root, port = Path(tempfile.mkdtemp(prefix="plumeforge-pg-")), _free_port()
    user = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []
    if user:
        shutil.chown(root, "postgres", "postgres")

    def run(*args: str) -> None:
        done = subprocess.run([*user, str(bindir / args[0]), *args[1:]], capture_output=True,
                              text=True, timeout=120)
        if done.returncode:
            raise PostgresError(f"{args[0]} failed:\n{done.stdout}\n{done.stderr}")

    try:
        run("initdb", "-D", str(root / "data"), "-A", "trust", "-U", "postgres", "-E", "UTF8",
            "--no-sync", "--no-instructions")
        run("pg_ctl", "-D", str(root / "data"), "-l", str(root / "server.log"), "-o",
            f"-p {port} -c listen_addresses=127.0.0.1 -k {root} -c fsync=off "
            "-c synchronous_commit=off -c full_page_writes=off", "-w", "-t", "60", "start")
        try:
            yield f"postgresql+psycopg://postgres@127.0.0.1:{port}/postgres"
        finally:
            run("pg_ctl", "-D", str(root / "data"), "-m", "immediate", "-w", "stop")
    finally:
        shutil.rmtree(root, ignore_errors=True)
