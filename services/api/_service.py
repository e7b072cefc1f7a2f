"""The service layer between the routers and the coordinator (and the store it owns).

Routers call these methods and turn what they return into JSON; they never
touch the store or build SQL. Bodies come validated by their pydantic models
(services.api._schemas); what a model cannot know is checked here: a run's
budget (``max_run_evaluations``), that its environment and start exist, that its
engine can be built, and the Infotaxis parameters file it names, read with the
server's ConfigSource (a bundled name or a file of a config dir, never a path).
Every refusal is an :class:`ApiError` with the field, the value and what is
allowed: unknown ids are NotFoundError (404), wrong states ConflictError (409),
bad input InvalidError (422).

Deleting a run removes it and its history from the store (``Store.delete_run``),
allowed only once the run is over, so no run loop still writes to it.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
from pydantic import ValidationError

from common.config import ConfigError, ConfigSource, ExperimentConfig, resolve_params_file
from common.evolution import Method, method_of
from services.api._errors import ConflictError, InvalidError, NotFoundError
from services.coordinator import CoordinatorApi, CoordinatorError
from services.store import (
    FINISHED_STATUSES,
    RUN_STATUSES,
    TRAJECTORY_KINDS,
    GenerationRecord,
    IndividualRecord,
    RunRecord,
    StoreError,
    TrajectoryRecord,
)

__all__ = ["RunService"]

_PER_INSTANCE = ("durations_s", "episodes")  # left out of a run's validation summary
_FINALS_KEPT = 100_000  # finished runs' validation summaries kept (then read again)


class RunService:
    """Runs, generations, individuals and trajectories over one coordinator."""

    def __init__(self, coordinator: CoordinatorApi, max_run_evaluations: int = 10**8,
                 configs: ConfigSource | None = None) -> None:
        self.coordinator = coordinator
        self.store = coordinator.store
        self.max_run_evaluations = max_run_evaluations
        # what a body may name (its params_file): names only, bundled or of the config dirs
        self.configs = configs if configs is not None else ConfigSource.names_only()
        # finished run -> its final validation's summary (None: it has none); a run gets it
        # before it is marked finished and never again, so it is read once per run
        self._finals: dict[str, dict[str, Any] | None] = {}
        self._lock = threading.Lock()
        self._engines: dict[str, Method] = {}

    # -- runs ----------------------------------------------------------------------
    def create_run(self, exp: ExperimentConfig, name: str | None = None) -> RunRecord:
        """Start `exp` (validated by the route) with its params_file read, if it fits the
        budget, the bundled configs and the engine."""
        plain = self.resolved(exp)  # not the API's subclass
        self.check(plain)
        return self.store.get_run(self.coordinator.submit(plain, name=name))

    def resolved(self, exp: ExperimentConfig) -> ExperimentConfig:
        """`exp` as a plain ExperimentConfig with df, r, tau read from the Infotaxis
        parameters file it names (found by `configs`: by name, never by path)."""
        data = exp.model_dump()
        try:
            data["infotaxis"] = resolve_params_file(data["infotaxis"], self.configs)
        except ConfigError as err:
            raise InvalidError(f"infotaxis.params_file: {err}",
                               ["body", "infotaxis", "params_file"],
                               exp.infotaxis.params_file) from None
        try:
            return ExperimentConfig.model_validate(data)
        except ValidationError as err:  # the file's numbers, e.g. a df of 0
            first = err.errors()[0]
            raise InvalidError(f"infotaxis.params_file {exp.infotaxis.params_file!r}: "
                               f"{first['msg']} ({'.'.join(map(str, first['loc']))})",
                               ["body", "infotaxis", "params_file"],
                               exp.infotaxis.params_file) from None

    def check(self, exp: ExperimentConfig) -> None:
        """InvalidError unless `exp` fits the budget, the bundled configs and the engine."""
        self._check_budget(exp)
        self._check_scenario(exp)
        self._check_engine(exp)

    def _check_budget(self, exp: ExperimentConfig) -> None:
        sizes = {"population": exp.population, "generations": exp.generations,
                 "evaluations": exp.evaluations}
        total = exp.population * exp.generations * exp.evaluations
        if total > self.max_run_evaluations:
            raise InvalidError(
                f"population × generations × evaluations = {' × '.join(map(str, sizes.values()))}"
                f" = {total} evaluations, over the limit of {self.max_run_evaluations} (setting "
                "max_run_evaluations, env PLUMEFORGE_MAX_RUN_EVALUATIONS)", ["body"], sizes,
                kind="run_too_large")

    @staticmethod
    def _check_engine(exp: ExperimentConfig) -> None:
        """What only the engine can tell: e.g. that the elite leaves room for offspring."""
        try:
            method_of(exp)
        except ValueError as err:
            elite = "no room for variation" in str(err)
            raise InvalidError(str(err), ["body", "elite_size"] if elite else ["body"],
                               exp.elite_size if elite else None,
                               kind="no_room_for_variation" if elite else "value_error"
                               ) from None

    @staticmethod
    def _check_scenario(exp: ExperimentConfig) -> None:
        """What only the bundled configs can tell: the environment exists, the start is its."""
        from common.config import environment_names
        from common.evolution import scenario_of

        names = environment_names()
        if exp.environment not in names:
            raise InvalidError(f"unknown environment; allowed: {', '.join(names)}",
                               ["body", "environment"], exp.environment)
        try:
            scenario_of(exp)
        except ValueError as err:
            loc: list[str | int] = ["body", "start"] if "start" in str(err) else ["body"]
            raise InvalidError(str(err), loc, exp.start if len(loc) > 1 else None) from None

    def list_runs(self, status: Any, offset: int, limit: int,
                  tag: str | None = None) -> tuple[int, list[RunRecord]]:
        if status is not None and status not in RUN_STATUSES:
            raise InvalidError(f"unknown status; allowed: {', '.join(RUN_STATUSES)}",
                          ["query", "status"], status)
        runs = [r for r in self.store.list_runs(status, with_state=False)
                if tag is None or tag in r.tags]
        return len(runs), runs[offset:offset + limit]

    def final_validations(self, runs: list[RunRecord]) -> dict[str, dict[str, Any]]:
        """The final validation of each finished run of `runs` (the latest one stored),
        summarised: its numbers without the per-instance lists, and the generation it
        validated. The run loop stores it before it marks the run finished, and nothing
        changes it after, so each run's is read from the store once (a runs list polled
        every second does not read every validation every second)."""
        finished = [r.run_id for r in runs if r.status == "finished"]
        missing = [run_id for run_id in finished if run_id not in self._finals]
        if missing:
            if len(self._finals) > _FINALS_KEPT:
                self._finals.clear()
            found: dict[str, dict[str, Any] | None] = dict.fromkeys(missing)
            stored = self.store.list_validations(missing[0] if len(missing) == 1 else None)
            for v in stored:  # by run, then generation: the last is the latest
                if v.run_id in found:
                    found[v.run_id] = {**{k: x for k, x in v.summary.items()
                                          if k not in _PER_INSTANCE},
                                       "generation": v.generation}
            self._finals.update(found)
        return {run_id: summary for run_id in finished
                if (summary := self._finals.get(run_id)) is not None}

    def set_tags(self, run_id: str, tags: list[str]) -> RunRecord:
        self.get_run(run_id)
        try:
            self.store.set_run_tags(run_id, tags)
        except StoreError as err:
            raise InvalidError(str(err), ["body", "tags"], tags) from None
        return self.get_run(run_id)

    def get_run(self, run_id: str, with_state: bool = False) -> RunRecord:
        """The run (NotFoundError if unknown); its engine state (the population's blob) only
        if asked for."""
        try:
            return self.store.get_run(run_id, with_state=with_state)
        except StoreError:
            raise NotFoundError(f"unknown run {run_id!r}", ["path", "run_id"], run_id) from None

    def control(self, run_id: str, action: str) -> RunRecord:
        """pause, resume or cancel; a transition the run's state forbids is a ConflictError."""
        run = self.get_run(run_id)
        try:
            getattr(self.coordinator, action)(run_id)
        except CoordinatorError as err:
            raise ConflictError(str(err), ["path", "run_id"], f"{run_id} ({run.status})") from None
        return self.get_run(run_id)

    def delete_run(self, run_id: str) -> None:
        run = self.get_run(run_id)
        if run.status not in FINISHED_STATUSES:
            over = ", ".join(FINISHED_STATUSES)
            raise ConflictError(f"run {run_id} is {run.status}; only {over} runs can be deleted "
                                "(cancel it first)", ["path", "run_id"], run.status)
        with self._lock:
            self._engines.pop(run_id, None)
        try:
            self.store.delete_run(run_id)
        except StoreError:  # deleted by a concurrent request
            raise NotFoundError(f"unknown run {run_id!r}", ["path", "run_id"], run_id) from None

    # -- generations and individuals -------------------------------------------------
    def generations(self, run_id: str, after: int = -1) -> list[GenerationRecord]:
        found = self.store.list_generations(run_id, since=after + 1)
        if not found:  # none yet, or no such run (404): only then is the run read
            self.get_run(run_id)
        return found

    def engine(self, run: RunRecord) -> Method:
        """The run's method (cached: building it builds the primitive set)."""
        with self._lock:
            if run.run_id not in self._engines:
                self._engines[run.run_id] = method_of(
                    ExperimentConfig.model_validate(run.experiment))
            return self._engines[run.run_id]

    def individuals(self, run_id: str, generation: int) -> list[IndividualRecord]:
        run = self.get_run(run_id)
        if not 0 <= generation < run.generations_done:
            raise NotFoundError(f"run {run_id} has no committed generation {generation} "
                           f"(committed: 0..{run.generations_done - 1})",
                           ["path", "generation"], generation)
        return self.store.list_individuals(run_id, generation)

    def individual(self, run_id: str, generation: int, index: int) -> IndividualRecord:
        found = [i for i in self.individuals(run_id, generation) if i.index == index]
        if not found:
            raise NotFoundError(f"generation {generation} has no individual {index}",
                           ["path", "index"], index)
        return found[0]

    def best_of_generation(self, run_id: str, generation: int) -> IndividualRecord:
        inds = self.individuals(run_id, generation)
        return inds[int(np.argmin([i.fitness for i in inds]))]

    def best_of_run(self, run_id: str) -> IndividualRecord:
        gens = self.generations(run_id)
        if not gens:
            raise NotFoundError(f"run {run_id} has no committed generation yet",
                           ["path", "run_id"], run_id)
        best = min(gens, key=lambda g: g.best_fitness)
        return self.best_of_generation(run_id, best.generation)

    def describe(self, run_id: str, ind: IndividualRecord) -> dict[str, Any]:
        """An individual as JSON: genome, pseudo-code (plain and simplified), fitness, metrics."""
        engine = self.engine(self.get_run(run_id))
        code = engine.describe(ind.payload)
        simplified = engine.describe(engine.simplified(ind.payload))
        return {"run_id": ind.run_id, "generation": ind.generation, "index": ind.index,
                "fitness": ind.fitness, "size": engine.size(ind.payload),
                "genome": ind.payload, "code": code, "code_simplified": simplified,
                "metrics": ind.metrics}

    # -- trajectories ----------------------------------------------------------------
    def trajectories(self, run_id: str, generation: int | None = None,
                     kind: str | None = None) -> list[TrajectoryRecord]:
        self.get_run(run_id)
        if kind is not None and kind not in TRAJECTORY_KINDS:
            raise InvalidError(f"unknown kind; allowed: {', '.join(TRAJECTORY_KINDS)}",
                               ["query", "kind"], kind)
        return self.store.list_trajectories(run_id, generation, kind)

    def trajectory(self, run_id: str, kind: str, generation: int,
                   index: int) -> TrajectoryRecord:
        for t in self.trajectories(run_id, generation, kind):
            if t.index == index:
                return t
        raise NotFoundError(f"run {run_id} has no {kind} trajectory {index} in generation "
                       f"{generation}", ["path", "index"], index)
