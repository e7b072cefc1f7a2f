"""/api/runs: runs, their generations, individuals, trajectories and validations.

The reads a dashboard repeats every few seconds (the runs, a run, its new generations;
and /api/workers) are ``async`` routes: a few store reads of a millisecond or two, run
on the event loop, with no hop to the thread pool and back (each hop waits for the
interpreter lock; under load that was most of a request's time, see
docs/measurements/api-load.md). Every route that may take longer, or waits for the
coordinator, stays a plain function, run in the thread pool.
"""

from __future__ import annotations

import zlib
from typing import Annotated, Any, Literal

import numpy as np
from fastapi import APIRouter, Body, Query, Request, Response

from services.api._openapi import CHANGING, READING, errors, links, run_links
from services.api._params import (
    After,
    Generation,
    GenerationFilter,
    Index,
    KindFilter,
    RunId,
    RunStatusFilter,
    ValidationId,
    empty_is_none,
)
from services.api._schemas import (
    MAX_INDEX,
    ExperimentIn,
    RunOut,
    RunPage,
    RunPatch,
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
SMALL_RUN = {"name": "example", "algorithm": "g1", "environment": "stable", "start": "corner",
             "population": 30, "generations": 3, "evaluations": 1}
THIS_RUN = "$request.path.run_id"


def _runs(request: Request) -> RunService:
    svc: RunService = request.app.state.runs
    return svc


def _validations(request: Request) -> ValidationService:
    svc: ValidationService = request.app.state.validations
    return svc


@router.post("", status_code=201, response_model=RunOut, responses={
    **errors(*READING, 422),
    # not best_of_run nor start_validation: they need a committed generation (404 before)
    **links(201, "the run, created and started", **run_links(
        "get_run", "pause_run", "resume_run", "cancel_run", "delete_run", "generations",
        "trajectories", "list_validations"))})
def create_run(request: Request,
               experiment: Annotated[ExperimentIn, Body(openapi_examples={
                   "small": {"summary": "a small GSynGP run", "value": SMALL_RUN}})],
               name: Annotated[str | None, Query(max_length=200, description="the run's "
                                                 "name (default: the experiment's)")] = None
               ) -> RunOut:
    """Create and start a run; 201 with its id. 422 if population × generations ×
    evaluations is over max_run_evaluations (PLUMEFORGE_MAX_RUN_EVALUATIONS)."""
    return run_out(_runs(request).create_run(experiment, name))


@router.get("", response_model=RunPage, responses={
    **errors(422),
    **links(200, "a page of runs, oldest first",
            **run_links("get_run", run_id="$response.body#/runs/0/run_id"))})
async def list_runs(request: Request,
              status: RunStatusFilter = None,
              tag: Annotated[str | None, Query(max_length=32, description="only runs with "
                                               "this tag; empty or absent: every run")] = None,
              offset: Annotated[int, Query(ge=0, le=MAX_INDEX)] = 0,
              limit: Annotated[int, Query(ge=1, le=1000)] = 100) -> RunPage:
    svc = _runs(request)
    total, runs = svc.list_runs(empty_is_none(status), offset, limit, empty_is_none(tag))
    validations = svc.final_validations(runs)
    return RunPage(total=total, offset=offset, limit=limit,
                   runs=[run_out(r, validations.get(r.run_id)) for r in runs])


@router.get("/{run_id}", response_model=RunOut, responses={
    **errors(404, 422),
    **links(200, "the run", **run_links("generations", "best_of_run", "trajectories",
                                        run_id=THIS_RUN))})
async def get_run(request: Request, run_id: RunId) -> RunOut:
    svc = _runs(request)
    run = svc.get_run(run_id)
    return run_out(run, svc.final_validations([run]).get(run_id))


@router.patch("/{run_id}", response_model=RunOut, responses={
    **errors(*READING, 404, 422), **links(200, "the run, relabelled", **run_links("get_run"))})
def patch_run(request: Request, run_id: RunId,
              patch: Annotated[RunPatch, Body(openapi_examples={
                  "tags": {"summary": "label a run", "value": {"tags": ["baseline", "g1"]}}})]
              ) -> RunOut:
    """Replace the run's tags (at any state of the run); filter with GET /api/runs?tag=."""
    svc = _runs(request)
    run = svc.set_tags(run_id, patch.tags)
    return run_out(run, svc.final_validations([run]).get(run_id))


CONTROL = errors(*CHANGING, 404, 409, 422)


@router.post("/{run_id}/pause", response_model=RunOut, responses={
    **CONTROL, **links(200, "the run, paused", **run_links("resume_run", "cancel_run"))})
def pause_run(request: Request, run_id: RunId) -> RunOut:
    """Stop after the generation in progress; 409 unless queued or running."""
    return run_out(_runs(request).control(run_id, "pause"))


@router.post("/{run_id}/resume", response_model=RunOut, responses={
    **CONTROL, **links(200, "the run, queued again", **run_links("pause_run", "cancel_run"))})
def resume_run(request: Request, run_id: RunId) -> RunOut:
    """Continue a paused or failed run from its last committed generation; 409 unless
    paused or failed."""
    return run_out(_runs(request).control(run_id, "resume"))


@router.post("/{run_id}/cancel", response_model=RunOut, responses={
    **CONTROL, **links(200, "the run, cancelled", **run_links("delete_run", "get_run"))})
def cancel_run(request: Request, run_id: RunId) -> RunOut:
    """Stop and drop the generation's jobs; 409 if already finished, cancelled or failed."""
    return run_out(_runs(request).control(run_id, "cancel"))


@router.delete("/{run_id}", status_code=204, responses=CONTROL)
def delete_run(request: Request, run_id: RunId) -> Response:
    """Delete a finished, cancelled or failed run (409 otherwise)."""
    _runs(request).delete_run(run_id)
    return Response(status_code=204)


@router.get("/{run_id}/generations", responses={
    **errors(404, 422),
    **links(200, "the committed generations' statistics", **{
        target: {"parameters": {"run_id": THIS_RUN, "generation": "$response.body#/0/generation"}}
        for target in ("best_of_generation", "individuals")})})
async def generations(request: Request, run_id: RunId, after: After = -1) -> list[dict[str, Any]]:
    return [generation_out(g) for g in _runs(request).generations(run_id, after)]


@router.get("/{run_id}/best", responses=errors(404, 422))
def best_of_run(request: Request, run_id: RunId) -> dict[str, Any]:
    svc = _runs(request)
    return clean(svc.describe(run_id, svc.best_of_run(run_id)))


@router.get("/{run_id}/generations/{generation}/best", responses=errors(404, 422))
def best_of_generation(request: Request, run_id: RunId, generation: Generation) -> dict[str, Any]:
    svc = _runs(request)
    return clean(svc.describe(run_id, svc.best_of_generation(run_id, generation)))


@router.get("/{run_id}/generations/{generation}/individuals", responses={
    **errors(404, 422),
    **links(200, "index, fitness and size of each individual", individual={"parameters": {
        "run_id": THIS_RUN, "generation": "$request.path.generation",
        "index": "$response.body#/0/index"}})})
def individuals(request: Request, run_id: RunId, generation: Generation) -> list[dict[str, Any]]:
    """Fitness and size of every individual of a generation, by index."""
    svc = _runs(request)
    method = svc.engine(svc.get_run(run_id))
    return clean([{"index": i.index, "fitness": i.fitness, "size": method.size(i.payload)}
                  for i in svc.individuals(run_id, generation)])


@router.get("/{run_id}/generations/{generation}/individuals/{index}",
            responses=errors(404, 422))
def individual(request: Request, run_id: RunId, generation: Generation,
               index: Index) -> dict[str, Any]:
    svc = _runs(request)
    return clean(svc.describe(run_id, svc.individual(run_id, generation, index)))


@router.get("/{run_id}/trajectories", responses={
    **errors(404, 422),
    **links(200, "the stored trajectories: shape and meta", trajectory={"parameters": {
        "run_id": THIS_RUN, "kind": "$response.body#/0/kind",
        "generation": "$response.body#/0/generation", "index": "$response.body#/0/index"}})})
def trajectories(request: Request, run_id: RunId, generation: GenerationFilter = None,
                 kind: KindFilter = None
                 ) -> list[dict[str, Any]]:
    """What is stored: the best of each generation, and the final validation's instances."""
    return clean([trajectory_out(t) for t in
                  _runs(request).trajectories(run_id, generation, empty_is_none(kind))])


@router.get("/{run_id}/trajectories/{kind}/{generation}/{index}",
            responses={**errors(404, 422),
                       200: {"content": {"application/json": {},
                                         "application/octet-stream": {}}}})
def trajectory(request: Request, run_id: RunId, kind: Literal["best", "validation"],
               generation: Generation, index: Index,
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


@router.post("/{run_id}/validations", status_code=202, responses={
    **errors(*READING, 404, 422),
    **links(202, "the validation, started", get_validation={"parameters": {
        "run_id": "$response.body#/run_id", "validation_id": "$response.body#/validation_id"}})})
def start_validation(request: Request, run_id: RunId,
                     body: Annotated[ValidationRequest | None, Body(openapi_examples={
                         "best": {"summary": "the run's best on 10 instances",
                                  "value": {"instances": 10}}})] = None) -> dict[str, Any]:
    """Validate in the background; poll GET .../validations/{validation_id}."""
    body = body or ValidationRequest()
    return _validations(request).start(run_id, body.instances, body.controller,
                                       body.generation)


@router.get("/{run_id}/validations", responses=errors(404, 422))
def list_validations(request: Request, run_id: RunId) -> dict[str, Any]:
    return clean(_validations(request).list(run_id))


@router.get("/{run_id}/validations/{validation_id}", responses=errors(404, 422))
def get_validation(request: Request, run_id: RunId,
                   validation_id: ValidationId) -> dict[str, Any]:
    return clean(_validations(request).get(run_id, validation_id))
