"""Request and response bodies of the API (pydantic), and record → JSON conversions.

Request bodies bound every string (max_length) and integer they take, so nothing a
client sends is unbounded: ExperimentIn is the experiment config with its free-text
fields bounded, ValidationRequest the body of a validation.
"""

from __future__ import annotations

import dataclasses
import json
import math
from functools import lru_cache
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, Strict, model_validator

from common.config import INTEGRAL, ExperimentConfig, InfotaxisSettings
from common.evolution import method_class
from services.store import (
    MAX_TAGS,
    TAG_PATTERN,
    GenerationRecord,
    RunRecord,
    TrajectoryRecord,
)

__all__ = ["MAX_INDEX", "ErrorBody", "ExperimentIn", "MethodView", "Problem", "RunOut", "RunPage",
           "RunPatch", "ValidationRequest", "clean", "finite", "generation_out", "run_out",
           "trajectory_out"]

MAX_INDEX = 2**31 - 1  # generations, indices, offsets: beyond any run, inside every store
Label = Annotated[str, Field(min_length=1, max_length=64)]


PARAMS_FILE_CHARS = 1024


class InfotaxisIn(InfotaxisSettings):
    """The experiment's `infotaxis` as a body gives it. The model reads no file: a
    `params_file` is a name, which RunService reads with the server's ConfigSource (bundled
    configs and the operator's config dirs, never a path)."""

    params_file: Annotated[str, Field(max_length=PARAMS_FILE_CHARS, description="with no "
                                      "df, r, tau: the name of a bundled Infotaxis "
                                      "parameters file (configs/infotaxis) or of a file in "
                                      "a config dir of the server, never a path; with "
                                      "them, kept as provenance")] | None = None


class ExperimentIn(ExperimentConfig):
    """An experiment config (configs/experiments/*.yaml as JSON) as POST /api/runs takes it."""

    description: Annotated[str, Field(max_length=2000)] = ""
    environment: Label = "stable"
    start: Label = "corner"
    infotaxis: InfotaxisIn = InfotaxisIn()

    @model_validator(mode="after")
    def _gpi_has_parameters(self) -> ExperimentIn:
        """gpi needs Infotaxis's parameters: df, r, tau, or a params_file to read them from
        (read after this, by the run service, so it may only be named here)."""
        if self.method == "gpi" and self.infotaxis.df is None and not (
                self.infotaxis.params_file):
            raise ValueError("method gpi needs infotaxis.df, r, tau or infotaxis.params_file "
                             "(the name of a bundled Infotaxis parameters file, e.g. "
                             "ei_stable_corner)")
        return self


class Problem(BaseModel):
    loc: list[str | int] = Field(description="where: body/query/path/header, then the field")
    msg: str = Field(description="what is wrong and what is allowed")
    type: str
    input: Any = Field(None, description="the value sent (NaN/±Infinity as strings)")


class ErrorBody(BaseModel):
    """Every 4xx body."""

    detail: list[Problem]


class MethodView(BaseModel):
    """How a client shows a run of this method (common.evolution Method.view)."""

    name: str = Field(description="the experiment's method: gp, gpi, ei, idb, ...")
    title: str = Field(description="a short title, e.g. 'GP g1' or 'EI'")
    individual: str = Field(description="what one individual is: 'controller' (a tree) or "
                                        "'parameters' (a GA vector)")
    size_unit: str = Field(description="what an individual's size counts")
    fitness_label: str = Field(description="what the fitness values measure")
    code_views: list[str] = Field(description="text forms of an individual: 'plain', and "
                                              "'simplified' (introns removed) for trees")
    edit_hint: str = Field(description="how the editor's text is changed")


class RunOut(BaseModel):
    run_id: str
    name: str
    status: str
    seed: int
    created_at: float
    updated_at: float
    generations_done: int
    generations: int
    best_fitness: float | None
    message: str
    experiment: dict[str, Any]
    method: MethodView
    tags: list[str] = Field(description="the run's labels (PATCH /api/runs/{run_id})")
    validation: dict[str, Any] | None = Field(
        None, description="the summary of the run's stored final validation (success_rate, "
        "its 95 % Wilson interval, instances, durations, generation); null until the run is "
        "finished")


class RunPatch(BaseModel):
    """What a client may change of a run: its labels."""

    model_config = ConfigDict(extra="forbid")

    tags: list[Annotated[str, Field(pattern=TAG_PATTERN)]] = Field(
        max_length=MAX_TAGS, description=f"the run's labels, replacing the old ones: at most "
        f"{MAX_TAGS}, each 1..32 letters, digits or . _ : - (repeats are dropped)")


class RunPage(BaseModel):
    total: int
    offset: int
    limit: int
    runs: list[RunOut]


class ValidationRequest(BaseModel):
    """Validate the run's best (or the best of `generation`), or a posted controller."""

    model_config = ConfigDict(extra="forbid")

    instances: Annotated[int, Strict(), Field(ge=1, le=1000, description="instances "
                                              "0..N-1"), INTEGRAL] = 30
    controller: str | None = Field(None, min_length=1, max_length=100_000,
                                   description="hand-edited controller text (the run's "
                                   "primitive set; for EI/IDB runs the line Infotaxis(Df = …, "
                                   "R = …, tau = …)); default: the run's best individual")
    generation: Annotated[int, Strict(), Field(ge=0, le=MAX_INDEX), INTEGRAL] | None = Field(
        None, description="best of this generation")


def finite(x: float | None) -> float | None:
    """JSON has no NaN/inf: they come out as null."""
    return None if x is None or not math.isfinite(x) else float(x)


def run_out(run: RunRecord, validation: dict[str, Any] | None = None) -> RunOut:
    """A run as the API shows it; `validation`: its stored final validation's summary."""
    return RunOut(run_id=run.run_id, name=run.name, status=run.status, seed=run.seed,
                  created_at=run.created_at, updated_at=run.updated_at,
                  generations_done=run.generations_done,
                  generations=int(run.experiment.get("generations", 0)),
                  best_fitness=finite(run.best_fitness), message=run.message,
                  experiment=run.experiment, method=MethodView(**method_view(run.experiment)),
                  tags=run.tags, validation=clean(validation))


def method_view(experiment: dict[str, Any]) -> dict[str, Any]:
    """The stored experiment's Method.view (validated once per distinct experiment)."""
    return _view(json.dumps(experiment, sort_keys=True))


@lru_cache(maxsize=256)
def _view(experiment_json: str) -> dict[str, Any]:
    exp = ExperimentConfig.model_validate_json(experiment_json)
    return method_class(exp).view(exp)


def generation_out(g: GenerationRecord) -> dict[str, Any]:
    """Its fields (not deep-copied: it is serialised at once), non-finite floats as None."""
    return {k: finite(v) if isinstance(v, float) else v
            for k in _GENERATION_FIELDS for v in (getattr(g, k),)}


_GENERATION_FIELDS = tuple(f.name for f in dataclasses.fields(GenerationRecord))


def trajectory_out(t: TrajectoryRecord, points: list[Any] | None = None) -> dict[str, Any]:
    out = {"run_id": t.run_id, "generation": t.generation, "kind": t.kind, "index": t.index,
           "shape": list(t.shape), "meta": t.meta}
    if points is not None:
        out["points"] = points  # [steps][robots][x_m, y_m, sensing]
    return out


def clean(value: Any) -> Any:
    """A JSON value with every NaN/inf float replaced by null (recursively)."""
    if isinstance(value, float):
        return finite(value)
    if isinstance(value, dict):
        return {k: clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [clean(v) for v in value]
    return value
