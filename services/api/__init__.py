"""The REST API (FastAPI): runs, results, validations, workers, environments, events.

``create_app(Settings(), coordinator)`` builds it; ``plumeforge up`` serves it
with uvicorn in the coordinator's process (:class:`ApiServer`). docs/api.md
lists the resources.
"""

from services.api._app import create_app
from services.api._errors import ApiError, ConflictError, InvalidError, NotFoundError
from services.api._events import EventHub, format_sse
from services.api._server import ApiServer
from services.api._service import RunService
from services.api._settings import Settings
from services.api._validations import ValidationService

__all__ = ["ApiError", "ApiServer", "ConflictError", "EventHub", "InvalidError", "NotFoundError",
           "RunService", "Settings", "ValidationService", "create_app", "format_sse"]
