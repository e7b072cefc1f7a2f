"""Validations started over the API, run on a thread pool so the event loop never blocks.

A validation re-evaluates a run's best individual (or a posted, hand-edited
controller in the run's primitive set, or for EI/IDB the edited
``Infotaxis(Df = …, R = …, tau = …)`` line) on instances 0..N−1 of the run's
scenario (common.controllers validate). Results are kept in this process
(they are not written over the run's own stored validation); the ones the
coordinator stored at each run's end are listed too.
"""

from __future__ import annotations

import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from common.config import ExperimentConfig
from common.controllers import validate
from common.evolution import Method, method_of
from services.api._errors import InvalidError, NotFoundError
from services.api._service import RunService

__all__ = ["ValidationService"]


class ValidationService:
    """Start, list and read validations; each runs on one thread of a bounded pool."""

    def __init__(self, runs: RunService, threads: int = 2) -> None:
        self.runs = runs
        self._pool = ThreadPoolExecutor(threads, thread_name_prefix="validation")
        self._lock = threading.Lock()
        self._jobs: dict[str, dict[str, Any]] = {}

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)

    def start(self, run_id: str, instances: int, controller: str | None = None,
              generation: int | None = None) -> dict[str, Any]:
        run = self.runs.get_run(run_id)
        method = method_of(ExperimentConfig.model_validate(run.experiment))
        if controller is not None:
            ctl, source = self._parse(method, controller), "controller"
        else:
            ind = (self.runs.best_of_run(run_id) if generation is None
                   else self.runs.best_of_generation(run_id, generation))
            ctl, source = method.controller(ind.payload), f"best of generation {ind.generation}"
        validation_id = uuid.uuid4().hex[:12]
        job: dict[str, Any] = {"validation_id": validation_id, "run_id": run_id, "source": source,
               "instances": instances, "status": "running", "created_at": time.time(),
               "finished_at": None, "result": None, "error": None}
        with self._lock:
            self._jobs[validation_id] = job
        self._pool.submit(self._work, job, ctl, method)
        return dict(job)

    @staticmethod
    def _parse(method: Method, text: str) -> Any:
        """The posted text (a controller, or EI/IDB's Infotaxis line) compiled."""
        try:
            return method.parse(text)
        except ValueError as err:
            raise InvalidError(str(err), ["body", "controller"], text[:200]) from None

    def _work(self, job: dict[str, Any], ctl: Any, method: Method) -> None:
        try:
            result = validate(ctl, method.scenario, job["instances"])
            out = result.record()
            status = "finished"
        except Exception as err:  # reported on the job, not lost in a thread
            out, status = {}, "failed"
            job["error"] = f"{type(err).__name__}: {err}"
        with self._lock:
            job.update(result=out or None, status=status, finished_at=time.time())

    def get(self, run_id: str, validation_id: str) -> dict[str, Any]:
        self.runs.get_run(run_id)
        with self._lock:
            job = self._jobs.get(validation_id)
            if job is None or job["run_id"] != run_id:
                raise NotFoundError(f"run {run_id} has no validation {validation_id!r}",
                               ["path", "validation_id"], validation_id)
            return dict(job)

    def list(self, run_id: str) -> dict[str, Any]:
        stored = [{"generation": v.generation, "created_at": v.created_at, **v.summary}
                  for v in self.runs.store.list_validations(self.runs.get_run(run_id).run_id)]
        with self._lock:
            started = [dict(j) for j in self._jobs.values() if j["run_id"] == run_id]
        return {"stored": stored, "requested": started}
