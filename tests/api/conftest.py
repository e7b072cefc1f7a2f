"""The API tests' session stacks, and a finished small run on each.

``stack``, ``client`` and ``finished_run`` are the in-process stack's
(tests/api/inprocess.py: the app, an in-process coordinator with one worker thread, a
SQLite file; no process, no socket) for every module but those in END_TO_END, which test
the CLI, the event stream over uvicorn and the worker processes: they get the same
fixtures on a real `plumeforge up` (tests/api/stack.py: SQLite, Zenoh, one worker process,
uvicorn). Any other test that needs the real one asks for ``real_stack``,
``real_client`` or ``real_finished_run``.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import httpx
import pytest

from tests.api.inprocess import InProcessStack, inprocess_stack
from tests.api.stack import Stack, experiment, running_stack, wait_run

END_TO_END = frozenset({"tests.api.test_client", "tests.api.test_events"})


def _real(request: pytest.FixtureRequest) -> bool:
    return request.module.__name__ in END_TO_END


@pytest.fixture(scope="session")
def real_stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    with running_stack(tmp_path_factory.mktemp("api")) as s:
        yield s


@pytest.fixture(scope="session")
def inprocess(tmp_path_factory: pytest.TempPathFactory) -> Iterator[InProcessStack]:
    with inprocess_stack(tmp_path_factory.mktemp("inprocess") / "api.db") as s:
        yield s


@pytest.fixture
def stack(request: pytest.FixtureRequest) -> Stack | InProcessStack:
    chosen: Stack | InProcessStack = request.getfixturevalue(
        "real_stack" if _real(request) else "inprocess")
    return chosen


@pytest.fixture
def client(stack: Stack | InProcessStack) -> Iterator[httpx.Client]:
    with stack.client() as c:
        yield c


@pytest.fixture
def real_client(real_stack: Stack) -> Iterator[httpx.Client]:
    with real_stack.client() as c:
        yield c


def _finished_run(stack: Stack | InProcessStack) -> dict[str, Any]:
    """A small run (population 30, 3 generations, 1 evaluation), finished."""
    with stack.client() as c:
        r = c.post("/api/runs", json=experiment(name="finished_small"))
        assert r.status_code == 201, r.text
        run = wait_run(c, r.json()["run_id"])
    assert run["status"] == "finished", run
    return run


@pytest.fixture(scope="session")
def inprocess_finished_run(inprocess: InProcessStack) -> dict[str, Any]:
    return _finished_run(inprocess)


@pytest.fixture(scope="session")
def real_finished_run(real_stack: Stack) -> dict[str, Any]:
    return _finished_run(real_stack)


@pytest.fixture
def finished_run(request: pytest.FixtureRequest) -> dict[str, Any]:
    """A small run (population 30, 3 generations, 1 evaluation), finished on `stack`."""
    run: dict[str, Any] = request.getfixturevalue(
        "real_finished_run" if _real(request) else "inprocess_finished_run")
    return run
