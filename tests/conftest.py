"""Shared test helpers, and the numba cache warmed before the first test."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from typing import Any

import pytest

from common.config import EnvironmentConfig, load_environment, with_overrides

# The services the tests start run at normal priority (`up`/`worker --nice`, default 5): the
# suite's files run side by side on the cores, and a niced stack would wait behind the
# others. tests/api/test_api_process.py checks the default itself.
os.environ.setdefault("PLUMEFORGE_NICE", "0")


def pytest_sessionstart(session: pytest.Session) -> None:
    """Compile the kernels once (tests/warm_kernels.py) on the main process, before xdist
    starts its workers and the tests their stacks; about 1 s when the cache is warm."""
    if hasattr(session.config, "workerinput") or os.environ.get("PLUMEFORGE_WARM") == "0":
        return
    subprocess.run([sys.executable, "-m", "tests.warm_kernels"], check=True, timeout=900,
                   stdout=subprocess.DEVNULL)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Files with a long (``slow``) test first, in their collected order, then the others:
    xdist's ``--dist loadfile --no-loadscope-reorder`` (make test) hands out files in this
    order, and a long file handed out last is the whole suite waiting on one worker. (Its
    default re-sorts files by their number of tests, which put the long files, with few
    tests each, last: pytest took 609 s on a fresh clone that way, 509 s this way.)"""
    slow = {item.path for item in items if item.get_closest_marker("slow")}
    items.sort(key=lambda item: item.path not in slow)  # stable: each file's order kept


@pytest.fixture(scope="session")
def postgres_url() -> Iterator[str]:
    """A real PostgreSQL server for this test process (tests/postgres.py), started on first
    use: the URL of a database the tests may wipe."""
    from tests.postgres import postgres_server

    with postgres_server() as url:
        yield url


def environment(name: str = "stable", **overrides: Any) -> EnvironmentConfig:
    """A bundled environment with dotted-path overrides, validated again.

    ``environment("stable", **{"wind.turbulence_std_mps": 0.0})``
    """
    return with_overrides(load_environment(name), overrides)
