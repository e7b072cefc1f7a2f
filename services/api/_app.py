"""The app factory: settings and the coordinator come in, nothing is read at import time."""

from __future__ import annotations

import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI
from fastapi.middleware.gzip import GZipMiddleware
from fastapi.staticfiles import StaticFiles

from services.api._auth import install_security
from services.api._campaigns import CampaignService
from services.api._catalog import Catalog
from services.api._errors import install_error_handlers
from services.api._events import EventHub
from services.api._hosts import AllowedHosts
from services.api._limits import BodyLimit
from services.api._openapi import operation_id
from services.api._routes_campaigns import router as campaigns_router
from services.api._routes_misc import router as misc_router
from services.api._routes_runs import router as runs_router
from services.api._schema_rules import install_schema_rules
from services.api._service import RunService
from services.api._settings import Settings
from services.api._validations import ValidationService
from services.campaigns import CampaignManager, RemoteCampaigns
from services.coordinator import CoordinatorApi

__all__ = ["DASHBOARD_DIR", "create_app"]

DASHBOARD_DIR = Path(__file__).parent / "dashboard"  # the static dashboard, served at /


def create_app(settings: Settings, coordinator: CoordinatorApi,
               campaigns: CampaignManager | RemoteCampaigns | None = None) -> FastAPI:
    """The REST API over `coordinator`: one in this process, or a RemoteCoordinator (the
    API served from a process of its own, as `plumeforge up` does).

    `campaigns` follows the campaigns (`plumeforge up` makes and starts one, so they go on
    without the API too); without it the app makes one and starts it with the app.

    What a submitted experiment or campaign may name (a base, a params_file) is
    ``settings.configs``: bundled configs and files of ``settings.config_dirs``, by name
    only. Requests for another host than ``settings.hosts`` get a 400 (services.api._hosts).
    """
    runs = RunService(coordinator, settings.max_run_evaluations, settings.configs)
    validations = ValidationService(runs, settings.validation_threads)
    manager: CampaignManager | RemoteCampaigns = (
        campaigns or CampaignManager(coordinator, settings.campaign_concurrency,
                                     configs=settings.configs))
    hub = EventHub(coordinator)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        hub.start()
        manager.start()
        validations.resume()  # what a stopped process left running starts again now
        try:
            yield
        finally:
            hub.close()
            validations.close()
            if campaigns is None:
                manager.close()

    app = FastAPI(title="plumeforge", version="1",
                  description="Runs, results, workers and events of a plumeforge coordinator.",
                  lifespan=lifespan, generate_unique_id_function=operation_id,
                  redirect_slashes=False)
    app.state.settings = settings
    app.state.coordinator = coordinator
    app.state.runs = runs
    app.state.validations = validations
    app.state.campaigns = CampaignService(runs, manager, settings.max_campaign_runs)
    app.state.catalog = Catalog(coordinator)
    app.state.events = hub
    app.state.started_at = time.time()
    install_error_handlers(app)
    install_security(app, settings)
    # large JSON (maps, filament tracks, trajectories) shrinks ~5×; the SSE stream is exempt.
    # Level 1, not starlette's 9: a 21 kB runs list takes 0.04 ms instead of 0.16 ms (34 kB
    # of generations: 0.05 instead of 0.45) for a body 14 % larger (1.5 kB instead of 1.35)
    app.add_middleware(GZipMiddleware, minimum_size=4096, compresslevel=1)
    app.add_middleware(BodyLimit, max_bytes=settings.max_body_bytes)
    app.add_middleware(AllowedHosts, hosts=settings.hosts)  # outermost: first
    app.include_router(runs_router)
    app.include_router(campaigns_router)
    app.include_router(misc_router)
    # every path no API route takes is a dashboard file; an API path asked with another
    # method is the route's 405 (a catch-all mount would take it as a file instead)
    app.router.default = StaticFiles(directory=DASHBOARD_DIR, html=True)
    install_schema_rules(app, settings.configs)
    return app
