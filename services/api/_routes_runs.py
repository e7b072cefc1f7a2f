"""/api/runs: runs, their generations, individuals, trajectories and validations."""

from __future__ import annotations

import zlib
from typing import Annotated, Any, Literal

import numpy as np
from fastapi import APIRouter, Body, Query, Request, Response

from services.api._schemas import (
    RunOut,
    RunPage,
    ValidationRequest,
    clean,
    generation_out,
    run_out,
    trajectory_out,
)
from services.api._service import RunService
from services.api._validations import ValidationService

__all__ = ["router"]

router = APIRouter(prefix="/api/runs", tags=["runs"])


def _runs(request: Request) -> RunService:
    svc: RunService = request.app.state.runs
    return svc


def _validations(request: Request) -> ValidationService:
    svc: ValidationService = request.app.state.validations
    return svc


@router.post("", status_code=201, response_model=RunOut)
def create_run(request: Request,
               experiment: Annotated[dict[str, Any], Body(
                   description="the experiment config as JSON (the YAML's JSON form)",
                   examples=[{"algorithm": "g1", "environment": "stable", "population": 30,
                              "generations": 3}])],
               name: Annotated[str | None, Query(max_length=200)] = None) -> RunOut:
    """Create and start a run; 201 with its id."""
    return run_out(_runs(request).create_run(experiment, name))


@router.get("", response_model=RunPage)
def list_runs(request: Request, status: str | None = None,
              offset: Annotated[int, Query(ge=0)] = 0,
              limit: Annotated[int, Query(ge=1, le=1000)] = 100) -> RunPage:
    total, runs = _runs(request).list_runs(status, offset, limit)
    return RunPage(total=total, offset=offset, limit=limit, runs=[run_out(r) for r in runs])


@router.get("/{run_id}", response_model=RunOut)
def get_run(request: Request, run_id: str) -> RunOut:
    return run_out(_runs(request).get_run(run_id))


@router.post("/{run_id}/pause", response_model=RunOut)
def pause_run(request: Request, run_id: str) -> RunOut:
    """Stop after the generation in progress; 409 unless queued or running."""
    return run_out(_runs(request).control(run_id, "pause"))


@router.post("/{run_id}/resume", response_model=RunOut)
def resume_run(request: Request, run_id: str) -> RunOut:
    """Continue a paused run from its last committed generation; 409 unless paused."""
    return run_out(_runs(request).control(run_id, "resume"))


@router.post("/{run_id}/cancel", response_model=RunOut)
def cancel_run(request: Request, run_id: str) -> RunOut:
    """Stop and drop the generation's jobs; 409 if already finished, cancelled or failed."""
    return run_out(_runs(request).control(run_id, "cancel"))


@router.delete("/{run_id}", status_code=204)
def delete_run(request: Request, run_id: str) -> Response:
    """Delete a finished, cancelled or failed run (409 otherwise)."""
    _runs(request).delete_run(run_id)
    return Response(status_code=204)


@router.get("/{run_id}/generations")
def generations(request: Request, run_id: str,
                after: Annotated[int, Query(ge=-1, description="only generations > after")]
                = -1) -> list[dict[str, Any]]:
    return [generation_out(g) for g in _runs(request).generations(run_id, after)]


@router.get("/{run_id}/best")
def best_of_run(request: Request, run_id: str) -> dict[str, Any]:
    svc = _runs(request)
    return clean(svc.describe(run_id, svc.best_of_run(run_id)))


@router.get("/{run_id}/generations/{generation}/best")
def best_of_generation(request: Request, run_id: str,
                       generation: int) -> dict[str, Any]:
    svc = _runs(request)
    return clean(svc.describe(run_id, svc.best_of_generation(run_id, generation)))


@router.get("/{run_id}/generations/{generation}/individuals")
def individuals(request: Request, run_id: str, generation: int) -> list[dict[str, Any]]:
    """Fitness and size of every individual of a generation, by index."""
    return clean([{"index": i.index, "fitness": i.fitness, "size": len(i.payload.get("sym", [])) or
             len(i.payload.get("genes", []))}
                  for i in _runs(request).individuals(run_id, generation)])


@router.get("/{run_id}/generations/{generation}/individuals/{index}")
def individual(request: Request, run_id: str, generation: int, index: int) -> dict[str, Any]:
    svc = _runs(request)
    return clean(svc.describe(run_id, svc.individual(run_id, generation, index)))


@router.get("/{run_id}/trajectories")
def trajectories(request: Request, run_id: str, generation: int | None = None,
                 kind: str | None = None) -> list[dict[str, Any]]:
    """What is stored: the best of each generation, and the final validation's instances."""
    return clean([trajectory_out(t) for t in
                  _runs(request).trajectories(run_id, generation, kind)])


@router.get("/{run_id}/trajectories/{kind}/{generation}/{index}",
            responses={200: {"content": {"application/json": {},
                                         "application/octet-stream": {}}}})
def trajectory(request: Request, run_id: str, kind: Literal["best", "validation"],
               generation: int, index: int,
               format: Literal["json", "binary"] = "json") -> Any:
    """JSON points [steps][robots][x_m, y_m, sensing], or the compact binary: zlib-compressed
    little-endian float32 with the shape in the X-Trajectory-Shape header."""
    t = _runs(request).trajectory(run_id, kind, generation, index)
    if format == "binary":
        return Response(t.data, media_type="application/octet-stream",
                        headers={"X-Trajectory-Shape": ",".join(map(str, t.shape)),
                                 "X-Trajectory-Dtype": "float32-le",
                                 "X-Trajectory-Encoding": "zlib"})
    points = np.frombuffer(zlib.decompress(t.data), dtype="<f4").reshape(t.shape)
    return clean(trajectory_out(t, points.tolist()))


@router.post("/{run_id}/validations", status_code=202)
def start_validation(request: Request, run_id: str,
                     body: ValidationRequest | None = None) -> dict[str, Any]:
    """Validate in the background; poll GET .../validations/{validation_id}."""
    body = body or ValidationRequest()
    return _validations(request).start(run_id, body.instances, body.controller,
                                       body.generation)


@router.get("/{run_id}/validations")
def list_validations(request: Request, run_id: str) -> dict[str, Any]:
    return clean(_validations(request).list(run_id))


@router.get("/{run_id}/validations/{validation_id}")
def get_validation(request: Request, run_id: str, validation_id: str) -> dict[str, Any]:
    return clean(_validations(request).get(run_id, validation_id))
