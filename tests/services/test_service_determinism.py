"""The same experiment gives identical numbers in-process, through `up` with 1 worker and 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.services.procs import (
    free_port,
    last_json,
    local_reference,
    spawn,
    stop,
    write_experiment,
)


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_up_equals_in_process(tmp_path: Path, workers: int) -> None:
    exp = write_experiment(tmp_path)
    reference = local_reference(exp)
    db = tmp_path / "run.db"
    up = spawn("up", "--workers", str(workers), "--db", str(db), "--zenoh",
               f"tcp/127.0.0.1:{free_port()}", "--submit", str(exp), "--exit-when-done",
               "--json", log=tmp_path / "up")
    try:
        assert up.wait(600) == 0, (tmp_path / "up.err").read_text()[-3000:]
    finally:
        stop(up)
    (summary,) = last_json(tmp_path / "up.out")
    assert summary["status"] == "finished"
    assert summary["best_fitness"] == reference["best_fitness"]
    assert summary["population_sha256"] == reference["population_sha256"]
    assert 0.0 <= summary["validation_success_rate"] <= 1.0
