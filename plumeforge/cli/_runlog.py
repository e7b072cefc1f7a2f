"""The log of `plumeforge up`: a line per run event, by run name, rather than a line
per generation per run keyed by id (650 interleaved lines for a few runs)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from plumeforge.cli._output import generation_info, validation_text

__all__ = ["RunLog"]


class RunLog:
    """Turns coordinator events into lines: a run started, a progress line every
    `every_generations` generations or `every_s` seconds (and its last generation), its
    end with the validation of its best; workers joining and leaving."""

    def __init__(self, store: Any, echo: Callable[[str], None], *, every_generations: int = 10,
                 every_s: float = 30.0, clock: Callable[[], float] = time.monotonic) -> None:
        self._store, self._echo, self._clock = store, echo, clock
        self._every_generations, self._every_s = every_generations, every_s
        self._last: dict[str, tuple[int, float]] = {}  # run -> (generation, time) last shown
        self._runs: dict[str, tuple[str, Any]] = {}  # run -> (name, total generations)

    def event(self, kind: str, data: dict[str, Any]) -> None:
        if kind == "generation":
            self._generation(data)
        elif kind == "run_status":
            self._status(data["run_id"], data["status"])
        elif kind in ("worker_joined", "worker_left"):
            self._echo(f"{kind.replace('_', ' ')}: {data['worker_id']}")

    def _generation(self, data: dict[str, Any]) -> None:
        run_id, generation, now = data["run_id"], data["generation"], self._clock()
        name, total = self._run(run_id)
        last = self._last.get(run_id)
        due = (last is None or generation - last[0] >= self._every_generations
               or now - last[1] >= self._every_s or generation + 1 == total)
        if due:
            self._last[run_id] = (generation, now)
            self._echo(f"run {name}: generation {generation + 1}/{total}, "
                       f"{generation_info(data)}")

    def _run(self, run_id: str) -> tuple[str, Any]:
        """A run's name and generations, read once (not once per generation: the log runs in
        the coordinator's process, beside the runs and the API)."""
        if run_id not in self._runs:
            run = self._store.get_run(run_id)
            self._runs[run_id] = (run.name, run.experiment.get("generations"))
        return self._runs[run_id]

    def _status(self, run_id: str, status: str) -> None:
        run = self._store.get_run(run_id)
        if status == "running":
            resumed = (f", from generation {run.generations_done + 1}"
                       if run.generations_done else "")
            self._echo(f"run {run.name} started ({run_id}): "
                       f"{run.experiment.get('generations')} generations{resumed}")
            return
        self._last.pop(run_id, None)
        self._runs.pop(run_id, None)
        if status != "finished":
            self._echo(f"run {run.name} {status}" + (f": {run.message}" if run.message else ""))
            return
        best = "-" if run.best_fitness is None else f"{run.best_fitness:.4f}"
        validations = self._store.list_validations(run_id)
        checked = (f"; validation {validation_text(validations[-1].summary)}"
                   if validations else "")
        self._echo(f"run {run.name} finished: best fitness {best} after "
                   f"{run.generations_done} generation(s){checked}")
