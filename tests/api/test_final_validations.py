"""A run's final validation in GET /api/runs and GET /api/runs/ID: shown for finished runs
only, and read from the store once per run, however often the list is polled.

In process, on a SQLite file of its own; the runs and validations are written to the store
as the run loop writes them (the validation first, then the status "finished")."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from common.config import ExperimentConfig
from services.store import RunRecord, Store, ValidationRecord
from tests.api.inprocess import InProcessStack, inprocess_stack
from tests.api.stack import experiment
from tests.services import store_records as rec

EXPERIMENT = ExperimentConfig.model_validate(experiment()).model_dump(mode="json")


@pytest.fixture
def counted(tmp_path: Path) -> Iterator[tuple[InProcessStack, list[str | None]]]:
    """The stack, and the run id of every list_validations call its API makes."""
    with inprocess_stack(tmp_path / "api.db", workers=0) as stack:
        store = stack.coordinator.store
        calls: list[str | None] = []
        real = store.list_validations

        def counting(run_id: str | None = None) -> list[ValidationRecord]:
            calls.append(run_id)
            return real(run_id)

        store.list_validations = counting  # type: ignore[method-assign]
        yield stack, calls


def _running(run_id: str) -> RunRecord:
    return dataclasses.replace(rec.run(run_id, status="running"), experiment=EXPERIMENT)


def _finish(store: Store, run_id: str, *rates: float) -> None:
    """A run whose loop stored one validation per rate (generations 0, 1, ...), then
    finished."""
    store.create_run(_running(run_id))
    for g, rate in enumerate(rates):
        store.add_validation(ValidationRecord(run_id, g, {
            "success_rate": rate, "instances": 2, "episodes": [{"success": 1.0}] * 2,
            "durations_s": [1.0, 2.0]}, 10.0 + g))
    store.set_run_status(run_id, "finished")


def _shown(runs: dict[str, Any]) -> dict[str, Any]:
    return {r["run_id"]: r["validation"] for r in runs["runs"]}


def test_each_finished_runs_validation_is_read_once(
        counted: tuple[InProcessStack, list[str | None]]) -> None:
    stack, calls = counted
    store = stack.coordinator.store
    _finish(store, "a", 0.5, 0.75)  # the latest stored is the one shown
    _finish(store, "b", 0.25)
    store.create_run(_running("c"))
    # a validation stored, the run not yet marked finished: not shown until it is
    store.add_validation(ValidationRecord("c", 4, {"success_rate": 1.0}, 20.0))
    with stack.client() as client:
        first = client.get("/api/runs").json()
        assert _shown(first) == {
            "a": {"success_rate": 0.75, "instances": 2, "generation": 1},
            "b": {"success_rate": 0.25, "instances": 2, "generation": 0}, "c": None}
        assert calls == [None]  # the two finished runs' at once
        for _ in range(5):
            assert client.get("/api/runs").json() == first
        assert client.get("/api/runs/a").json()["validation"] == _shown(first)["a"]
        assert calls == [None]
        store.set_run_status("c", "finished")
        assert _shown(client.get("/api/runs").json())["c"] == {"success_rate": 1.0,
                                                                "generation": 4}
        assert calls == [None, "c"]  # only the newly finished run's
        _finish(store, "d")  # finished without a validation: read once, shown as none
        assert client.get("/api/runs/d").json()["validation"] is None
        assert _shown(client.get("/api/runs").json())["d"] is None
        assert calls == [None, "c", "d"]
