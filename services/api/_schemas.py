"""Request and response bodies of the API (pydantic), and record → JSON conversions."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from services.store import GenerationRecord, RunRecord, TrajectoryRecord

__all__ = ["RunOut", "RunPage", "ValidationRequest", "clean", "finite", "generation_out", "run_out",
           "trajectory_out"]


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


class RunPage(BaseModel):
    total: int
    offset: int
    limit: int
    runs: list[RunOut]


class ValidationRequest(BaseModel):
    """Validate the run's best (or the best of `generation`), or a posted controller."""

    model_config = ConfigDict(extra="forbid")

    instances: int = Field(30, ge=1, le=1000, description="instances 0..N-1")
    controller: str | None = Field(None, max_length=100_000,
                                   description="hand-edited controller text (the run's "
                                   "primitive set; for EI/IDB runs the line Infotaxis(Df = …, "
                                   "R = …, tau = …)); default: the run's best individual")
    generation: int | None = Field(None, ge=0, description="best of this generation")


def finite(x: float | None) -> float | None:
    """JSON has no NaN/inf: they come out as null."""
    return None if x is None or not math.isfinite(x) else float(x)


def run_out(run: RunRecord) -> RunOut:
    return RunOut(run_id=run.run_id, name=run.name, status=run.status, seed=run.seed,
                  created_at=run.created_at, updated_at=run.updated_at,
                  generations_done=run.generations_done,
                  generations=int(run.experiment.get("generations", 0)),
                  best_fitness=finite(run.best_fitness), message=run.message,
                  experiment=run.experiment)


def generation_out(g: GenerationRecord) -> dict[str, Any]:
    d = dataclasses.asdict(g)
    return {k: finite(v) if isinstance(v, float) else v for k, v in d.items()}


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
