"""/api/workers, /api/experiments, /api/schema, /api/environments, /api/events, /api/health,
/api/version."""

from __future__ import annotations

import time
from importlib.metadata import PackageNotFoundError, version
from typing import Annotated, Any

from fastapi import APIRouter, Query, Request, Response
from fastapi.responses import StreamingResponse

from services.api._catalog import Catalog
from services.api._events import EventHub
from services.api._openapi import errors, links
from services.api._params import Name, RunIdFilter

__all__ = ["router"]

router = APIRouter(prefix="/api")


def _catalog(request: Request) -> Catalog:
    cat: Catalog = request.app.state.catalog
    return cat


@router.get("/health", tags=["meta"])
def health(request: Request) -> dict[str, Any]:
    started: float = request.app.state.started_at
    return {"status": "ok", "uptime_s": time.time() - started,
            "busy": request.app.state.coordinator.busy()}


@router.get("/version", tags=["meta"])
def api_version() -> dict[str, str]:
    try:
        v = version("plumeforge")
    except PackageNotFoundError:  # a plain checkout
        v = "unknown"
    return {"plumeforge": v, "api": "1"}


@router.get("/workers", tags=["workers"], responses=errors(422))
async def workers(request: Request, live: bool = False) -> dict[str, Any]:
    """Workers live and past: processes, evaluations, throughput, jobs in flight."""
    return _catalog(request).workers(live)


@router.get("/methods", tags=["experiments"])
def methods() -> list[dict[str, Any]]:
    """Every registered evolution method (an experiment's `method`): what it evolves, what an
    individual is, and the JSON schema of the experiment fields only it reads."""
    from common.evolution import METHODS

    return [cls.schema() for cls in METHODS.values()]


@router.get("/experiments", tags=["experiments"], responses=links(
    200, "the templates", experiment={"parameters": {"name": "$response.body#/0/name"}}))
def experiments(request: Request) -> list[dict[str, Any]]:
    """The bundled experiment templates (configs/experiments): a run starts from one."""
    return _catalog(request).experiments()


@router.get("/experiments/{name}", tags=["experiments"], responses={
    **errors(404, 422),
    **links(200, "the template", create_run={"requestBody": "$response.body"})})
def experiment(request: Request, name: Name) -> dict[str, Any]:
    """One template as the JSON that POST /api/runs takes."""
    exp = _catalog(request).experiment(name)
    return dict(exp.model_dump(mode="json", exclude_none=True))


@router.get("/schema/experiment", tags=["experiments"])
def experiment_schema() -> dict[str, Any]:
    """`schema`: the JSON schema of POST /api/runs's body, with the allowed `method`,
    `environment` and `start` values as enums; `methods`: the fields each method reads
    alone (the others, `shared`, every method reads); `starts`: each environment's."""
    return Catalog.experiment_schema()


@router.get("/schema/campaign", tags=["campaigns"])
def campaign_schema() -> dict[str, Any]:
    """`schema`: the JSON schema of a campaign config (POST /api/campaigns); `metrics`:
    what a trial measures (key: label with its unit), the values of `compare.metrics`."""
    return Catalog.campaign_schema()


@router.get("/environments", tags=["environments"], responses=links(
    200, "the names", environment={"parameters": {"name": "$response.body#/0"}}))
def environments(request: Request) -> list[str]:
    return _catalog(request).environment_names()


@router.get("/environments/{name}", tags=["environments"], responses=errors(404, 422))
def environment(request: Request, name: Name) -> dict[str, Any]:
    return _catalog(request).environment(name).model_dump(mode="json")


@router.get("/environments/{name}/map", tags=["environments"], responses=errors(404, 422))
def plume_map(request: Request, name: Name,
              seed: Annotated[int, Query(ge=0, le=2**31 - 1)] = 0,
              cell_m: Annotated[float, Query(ge=0.1, le=10.0)] = 0.5) -> dict[str, Any]:
    """Time-averaged concentration and detection-frequency maps of instance `seed`."""
    return _catalog(request).plume_map(name, seed, cell_m)


@router.get("/environments/{name}/filaments", tags=["environments"],
            responses=errors(404, 422))
def filaments(request: Request, name: Name,
              seed: Annotated[int, Query(ge=0, le=2**31 - 1)] = 0,
              stride: Annotated[int, Query(ge=1, le=100, description="every stride-th frame")]
              = 1) -> dict[str, Any]:
    """Positions and radii of the live filaments of instance `seed`, frame by frame."""
    return _catalog(request).filaments(name, seed, stride)


@router.get("/environments/{name}/plume.png", tags=["environments"],
            responses={**errors(404, 422), 200: {"content": {"image/png": {}}}})
def plume_png(request: Request, name: Name,
              seed: Annotated[int, Query(ge=0, le=2**31 - 1)] = 0) -> Response:
    return Response(_catalog(request).plume_png(name, seed), media_type="image/png")


@router.get("/events", tags=["events"], responses={
    **errors(422), 200: {"content": {"text/event-stream": {}}}})
async def events(request: Request, run_id: RunIdFilter = None) -> StreamingResponse:
    """Server-Sent Events: run_status, generation, worker_joined, worker_left."""
    hub: EventHub = request.app.state.events
    return StreamingResponse(hub.stream(run_id), media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
