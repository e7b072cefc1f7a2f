"""Validations started over the API, run on a thread pool so the event loop never blocks.

A validation re-evaluates a run's best individual (or a posted, hand-edited
controller in the run's primitive set, or for EI/IDB the edited
``Infotaxis(Df = …, R = …, tau = …)`` line) on instances 0..N−1 of the run's
scenario (common.controllers validate). Every requested validation is kept in the
store from the moment it is accepted (running, then finished or failed), so a
restart loses none: the ones a stopped process left running are started again when the
API starts. They are never written over the run's own
stored validation; that one is listed too.

Beside each, the random walk (configs/controllers/random_walk.txt, the fidelity
harness's baseline) validated on the same scenario and instances: deterministic, so
computed once per (scenario, N) in this process. Two finished validations on the same
N are paired instance by instance (exact McNemar test on the successes).
"""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from common.controllers import (
    BASELINE_CONTROLLER,
    CompiledController,
    Scenario,
    baseline_record,
    validate,
    wilson_interval,
)
from common.evolution import Method
from services.api._errors import InvalidError, NotFoundError
from services.api._service import RunService
from services.store import RequestedValidationRecord, RunRecord, StoreError

__all__ = ["BASELINE", "PAIRED_LATEST", "ValidationService", "paired"]

BASELINE = BASELINE_CONTROLLER  # the bundled controller shown beside every validation
PAIRED_LATEST = 10  # list(): pairs among this many latest finished validations per N


def _interval(summary: dict[str, Any]) -> dict[str, Any]:
    """A summary with its successes and Wilson 95% interval (stored before they were kept:
    computed from the rate and n, as ValidationResult.summary does)."""
    if "success_ci_low" in summary or not summary.get("instances"):
        return summary
    n = int(summary["instances"])
    k = round(summary["success_rate"] * n)
    low, high = wilson_interval(k, n)
    return {**summary, "successes": k, "success_ci_low": low, "success_ci_high": high}


def paired(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """Two validations' records on the same instances, instance by instance: the counts of
    the 2×2 table of successes, b − a in success rate, and the exact McNemar p-value."""
    from statsmodels.stats.contingency_tables import mcnemar

    sa = [bool(e["success"]) for e in a["episodes"]]
    sb = [bool(e["success"]) for e in b["episodes"]]
    if len(sa) != len(sb):
        raise ValueError(f"validations on {len(sa)} and {len(sb)} instances are not paired")
    both = sum(x and y for x, y in zip(sa, sb, strict=True))
    a_only = sum(x and not y for x, y in zip(sa, sb, strict=True))
    b_only = sum(y and not x for x, y in zip(sa, sb, strict=True))
    neither = len(sa) - both - a_only - b_only
    p = float(mcnemar([[both, a_only], [b_only, neither]], exact=True).pvalue)
    return {"instances": len(sa), "both": both, "a_only": a_only, "b_only": b_only,
            "neither": neither, "b_minus_a": (b_only - a_only) / len(sa) if sa else 0.0,
            "mcnemar_p": p}


class ValidationService:
    """Start, list and read validations; each runs on one thread of a bounded pool."""

    def __init__(self, runs: RunService, threads: int = 2) -> None:
        self.runs = runs
        self.store = runs.store
        self._pool = ThreadPoolExecutor(threads, thread_name_prefix="validation")
        self._final_best: dict[str, int | None] = {}  # finished run -> its best's generation
        self._resumed = False  # resume() done (under _resuming)
        self._resuming = threading.Lock()

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)

    def resume(self) -> None:
        """Start again what a stopped process left running (its request says what): once,
        when the app starts (and, should it not have, on the first start, get or list)."""
        with self._resuming:
            if self._resumed:
                return
            self._resumed = True
        for rec in self.store.list_requested_validations():
            if rec.status != "running":
                continue
            try:
                run = self.runs.get_run(rec.run_id)
                method = self.runs.engine(run)
                ctl = self._controller(run, method, rec.request)
            except Exception as err:  # said on the record, not lost
                self._put(dataclasses.replace(rec, status="failed", finished_at=time.time(),
                                              error=f"{type(err).__name__}: {err}"))
                continue
            self._pool.submit(self._work, rec, ctl, method)

    def start(self, run_id: str, instances: int, controller: str | None = None,
              generation: int | None = None) -> dict[str, Any]:
        self.resume()
        run = self.runs.get_run(run_id)
        method = self.runs.engine(run)
        if controller is not None:
            request: dict[str, Any] = {"instances": instances, "controller": controller}
            source = "controller"
        else:
            ind = (self.runs.best_of_run(run_id) if generation is None
                   else self.runs.best_of_generation(run_id, generation))
            request = {"instances": instances, "generation": ind.generation}
            source = f"best of generation {ind.generation}"
        ctl = self._controller(run, method, request)  # a text that does not parse: 422
        rec = RequestedValidationRecord(uuid.uuid4().hex[:12], run_id, request, source,
                                        "running", time.time())
        self.store.put_requested_validation(rec)
        self._pool.submit(self._work, rec, ctl, method)
        return _job(rec)

    def _controller(self, run: RunRecord, method: Method,
                    request: dict[str, Any]) -> CompiledController:
        """The posted text (a controller, or EI/IDB's Infotaxis line) or the generation's
        best, compiled."""
        text = request.get("controller")
        if text is None:
            return method.controller(
                self.runs.best_of_generation(run.run_id, request["generation"]).payload)
        try:
            return method.parse(text)
        except ValueError as err:
            raise InvalidError(str(err), ["body", "controller"], text[:200]) from None

    def _work(self, rec: RequestedValidationRecord, ctl: CompiledController,
              method: Method) -> None:
        n = rec.request["instances"]
        try:
            result = validate(ctl, method.scenario, n).record()
            result["baseline"] = self.baseline(method.scenario, n)
            done = dataclasses.replace(rec, status="finished", finished_at=time.time(),
                                       result=result)
        except Exception as err:  # reported on the job, not lost in a thread
            done = dataclasses.replace(rec, status="failed", finished_at=time.time(),
                                       error=f"{type(err).__name__}: {err}")
        self._put(done)

    def _put(self, rec: RequestedValidationRecord) -> None:
        # StoreError: the run was deleted meanwhile, and its validations with it
        with contextlib.suppress(StoreError):
            self.store.put_requested_validation(rec)

    @staticmethod
    def baseline(scenario: Scenario, instances: int) -> dict[str, Any]:
        """The random walk's validation record on `scenario`'s instances 0..instances−1."""
        return baseline_record(scenario, instances)

    def get(self, run_id: str, validation_id: str) -> dict[str, Any]:
        self.resume()
        self.runs.get_run(run_id)
        for rec in self.store.list_requested_validations(run_id):
            if rec.validation_id == validation_id:
                return _job(rec)
        raise NotFoundError(f"run {run_id} has no validation {validation_id!r}",
                            ["path", "validation_id"], validation_id)

    def list(self, run_id: str) -> dict[str, Any]:
        self.resume()
        run = self.runs.get_run(run_id, with_state=True)  # for _best_generation
        method = self.runs.engine(run)
        stored = [{"generation": v.generation, "created_at": v.created_at,
                   "best_generation": self._best_generation(run, method),
                   **_interval(v.summary),  # the run loop stores it with its baseline
                   "baseline": v.summary.get("baseline")
                   or self.baseline(method.scenario, v.summary["instances"])}
                  for v in self.store.list_validations(run.run_id)]
        requested = [_job(r) for r in self.store.list_requested_validations(run.run_id)]
        return {"stored": stored, "requested": requested,
                "comparisons": _comparisons(requested)}

    def _best_generation(self, run: RunRecord, method: Method) -> int | None:
        """The generation the run's best (GET .../best) comes from, when it is the individual
        the run's end validated (the best survivor of the final state); None otherwise."""
        if run.run_id not in self._final_best:
            found = None
            if run.engine_state is not None and run.generations_done:
                final, _ = method.best(method.loads(run.engine_state))
                best = self.runs.best_of_run(run.run_id)
                found = best.generation if best.payload == final else None
            self._final_best[run.run_id] = found
        return self._final_best[run.run_id]


def _job(rec: RequestedValidationRecord) -> dict[str, Any]:
    """A requested validation as the API shows it."""
    return {"validation_id": rec.validation_id, "run_id": rec.run_id, "source": rec.source,
            "instances": rec.request["instances"],
            "status": rec.status, "created_at": rec.created_at, "finished_at": rec.finished_at,
            "result": _interval(rec.result) if rec.result else None, "error": rec.error}


def _comparisons(jobs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Every pair (older a, newer b) among the PAIRED_LATEST latest finished validations of
    each N."""
    out = []
    finished = [j for j in jobs if j["status"] == "finished"]
    for n in sorted({j["instances"] for j in finished}):
        latest = [j for j in finished if j["instances"] == n][-PAIRED_LATEST:]
        out += [{"a": a["validation_id"], "b": b["validation_id"],
                 **paired(a["result"], b["result"])}
                for a, b in itertools.combinations(latest, 2)]
    return out
