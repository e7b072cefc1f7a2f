"""One real stack for the module-scoped API tests, and a finished small run on it."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import httpx
import pytest

from tests.api.stack import Stack, experiment, running_stack, wait_run


@pytest.fixture(scope="session")
def stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    with running_stack(tmp_path_factory.mktemp("api")) as s:
        yield s


@pytest.fixture
def client(stack: Stack) -> Iterator[httpx.Client]:
    with stack.client() as c:
        yield c


@pytest.fixture(scope="session")
def finished_run(stack: Stack) -> dict[str, Any]:
    """A small run (population 30, 3 generations, 1 evaluation), finished."""
    with stack.client() as c:
        r = c.post("/api/runs", json=experiment(name="finished_small"))
        assert r.status_code == 201, r.text
        run = wait_run(c, r.json()["run_id"])
    assert run["status"] == "finished", run
    return run
