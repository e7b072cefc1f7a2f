"""The REST API (FastAPI): runs, results, validations, workers, environments, events.

``create_app(Settings(), coordinator)`` builds it and :class:`ApiServer` serves it
with uvicorn from a thread; ``plumeforge up`` does that in a process of its own, over a
RemoteCoordinator (plumeforge/api_process.py). docs/api.md lists the resources.
"""

from services.api._app import create_app
from services.api._errors import ApiError, ConflictError, InvalidError, NotFoundError
from services.api._events import STREAMED_KINDS, EventHub, format_sse
from services.api._server import ApiServer
from services.api._service import RunService
from services.api._settings import Settings
from services.api._validations import ValidationService

__all__ = ["STREAMED_KINDS", "ApiError", "ApiServer", "ConflictError", "EventHub", "InvalidError",
           "NotFoundError", "RunService", "Settings", "ValidationService", "create_app",
           "format_sse"]
