"""What /openapi.json says beyond the signatures: the error statuses each route returns and
the OpenAPI links between operations (a created run's id feeds its other operations).

Operation ids are the route functions' names (``create_run``, ``get_run``, ...), which the
links name.
"""

from __future__ import annotations

from typing import Any

from fastapi.routing import APIRoute

from services.api._schemas import ErrorBody

__all__ = ["CHANGING", "READING", "errors", "links", "operation_id", "run_links"]

_WHY = {
    400: "the body could not be read (not UTF-8)",
    401: "a missing or wrong Bearer token (only when PLUMEFORGE_API_TOKEN is set)",
    404: "an unknown run, generation, individual, trajectory, validation or config; for a "
         "run's best (and a validation of it), a run without a committed generation yet",
    409: "a transition the run's state forbids",
    413: "the body is over max_body_bytes (PLUMEFORGE_MAX_BODY_BYTES)",
    422: "a bad body, query or path value, naming the field",
}
CHANGING = (401, 413)  # a token when one is set; any request may carry a body
READING = (400, *CHANGING)  # and the routes that read one


def operation_id(route: APIRoute) -> str:
    return route.name


def errors(*codes: int) -> dict[int | str, dict[str, Any]]:
    """The `responses=` entries of these error statuses, with the error body's schema."""
    return {code: {"model": ErrorBody, "description": _WHY[code]} for code in codes}


def links(status: int, description: str, **targets: dict[str, Any]) -> dict[int | str,
                                                                            dict[str, Any]]:
    """A success response's links: target operation id → its parameters/requestBody."""
    return {status: {"description": description,
                     "links": {target: {"operationId": target, **how}
                               for target, how in targets.items()}}}


def run_links(*targets: str, run_id: str = "$response.body#/run_id") -> dict[str, Any]:
    """Links that pass a run's id (from the response, by default) to each target."""
    return {target: {"parameters": {"run_id": run_id}} for target in targets}
