"""The API in this process for the API tests: no `plumeforge up`, no socket, no Zenoh.

``create_app(Settings(), coordinator)`` over a coordinator on the in-process transport
(:func:`plumeforge.local.local_coordinator`) with worker threads (the real worker loop),
served by starlette's TestClient. The app's lifespan (the event hub, the validation pool)
runs once for the stack's life, on one event loop that every client of the stack shares, as
uvicorn runs one loop for every connection. tests/api/stack.py's :class:`Stack` is the real
stack, for the tests of the wire, the CLI and the processes.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

import pytest
from anyio.from_thread import BlockingPortal
from fastapi import FastAPI

from plumeforge.local import local_coordinator
from services.api import Settings, create_app
from services.coordinator import Coordinator
from services.store import open_store

with warnings.catch_warnings():  # starlette would rather have httpx2; these tests use httpx
    warnings.filterwarnings("ignore", "Using `httpx` with `starlette.testclient`")
    from fastapi.testclient import TestClient

__all__ = ["BASE_URL", "InProcessStack", "inprocess_stack"]

BASE_URL = "http://127.0.0.1"


class StackClient(TestClient):
    """A TestClient on the stack's running app: entering it does not run the lifespan again
    (a second run would start a second hub and close the validation pool at its exit)."""

    def __init__(self, app: FastAPI, portal: BlockingPortal, headers: dict[str, str]) -> None:
        # follow_redirects=False: as Stack.client()'s httpx.Client (TestClient follows them);
        # the host a loopback `up` serves (TestClient's own, testserver, is no such host)
        super().__init__(app, base_url=BASE_URL, headers=headers, follow_redirects=False)
        self.portal = portal  # every request runs on the stack's event loop

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class InProcessStack:
    """What the API tests use of a stack: a client (with a token or not), the settings the
    app was built with, the coordinator and, when it is a SQLite file, the database."""

    app: FastAPI
    coordinator: Coordinator
    settings: Settings
    db: Path | None
    portal: BlockingPortal

    def client(self, token: str | None = None) -> StackClient:
        """base_url http://127.0.0.1, with ``Authorization: Bearer <token>`` if given."""
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        return StackClient(self.app, self.portal, headers)


@contextmanager
def inprocess_stack(db: Path | None = None, env: dict[str, str] | None = None,
                    workers: int = 1, **coordinator_options: Any) -> Iterator[InProcessStack]:
    """The app over an in-process coordinator with `workers` worker threads, on the SQLite
    file `db` (a memory store if None); its Settings read from the environment plus `env`
    (``PLUMEFORGE_*``, as ``running_stack(env=...)`` gives them to `plumeforge up`).

    `coordinator.start()` is not called: a new store has no run to resume, and it also
    retunes this process's garbage collector (gc.freeze), which would outlive the stack.
    """
    with pytest.MonkeyPatch.context() as patch:
        for name, value in (env or {}).items():
            patch.setenv(name, value)
        settings = Settings()
    store = open_store(db) if db is not None else None
    with local_coordinator(store, workers=workers, **coordinator_options) as coordinator:
        app = create_app(settings, coordinator)
        # the lifespan, from here to the end of the stack
        with TestClient(app, base_url=BASE_URL) as running:
            assert running.portal is not None
            yield InProcessStack(app, coordinator, settings, db, running.portal)
