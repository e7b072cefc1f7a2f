"""Messages between the coordinator and the workers (JSON over Zenoh).

Every incoming message is decoded with :func:`decode`, which enforces the
size cap and the schema: a forged or malformed message raises
:class:`WireError` and is dropped by the caller, never half-applied.
"""

from __future__ import annotations

from typing import Annotated, Any, TypeVar

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StringConstraints,
    ValidationError,
    model_validator,
)

__all__ = [
    "MAX_MESSAGE_BYTES",
    "MAX_METRIC_KEYS",
    "MAX_METRIC_ROWS",
    "PROTOCOL",
    "Hello",
    "ItemResult",
    "JobItem",
    "JobMessage",
    "ResultMessage",
    "WireError",
    "decode",
    "encode",
]

PROTOCOL = 3  # 2: a job's ticket, which its result must carry; 3: no `noop` flag on jobs
MAX_MESSAGE_BYTES = 16 * 1024 * 1024
_ID = r"^[A-Za-z0-9_.:-]{1,128}$"
_TICKET = r"^[0-9a-f]{32}$"

MAX_METRIC_ROWS = 128  # an experiment has at most 100 evaluations (ExperimentConfig)
MAX_METRIC_KEYS = 32  # an evaluation's figures: 9 today
MetricName = Annotated[str, StringConstraints(max_length=32)]

M = TypeVar("M", bound=BaseModel)


class WireError(ValueError):
    """A message that is too large, not JSON, or not of the expected schema."""


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, ser_json_inf_nan="constants")


class JobItem(_Message):
    index: Annotated[int, Field(ge=0)]
    payload: dict[str, Any]


class JobMessage(_Message):
    """Evaluate these individuals of one generation of one run."""

    protocol: int = PROTOCOL
    job_id: Annotated[str, Field(pattern=_ID)]
    attempt: Annotated[int, Field(ge=1)]
    run_id: Annotated[str, Field(pattern=_ID)]
    generation: Annotated[int, Field(ge=0)]
    experiment: str  # ExperimentConfig JSON
    items: list[JobItem]
    # A secret drawn when this attempt is handed to a poller; only that poller's session
    # receives it (a query's reply goes to its querier alone), and its result or release
    # must carry it back. Empty until the job is handed out.
    ticket: Annotated[str, Field(pattern=r"^([0-9a-f]{32})?$")] = ""


class ItemResult(_Message):
    index: Annotated[int, Field(ge=0)]
    # JSON may spell NaN and ±Infinity; the coordinator refuses them (and any fitness
    # outside the fitness function's range) when it checks the result against its job
    fitness: float
    # one row per evaluation, each a few named figures: bounded here, so that junk keys
    # never reach the store; the coordinator checks the exact keys (Method.outcome_error)
    metrics: Annotated[list[Annotated[dict[MetricName, float], Field(max_length=MAX_METRIC_KEYS)]],
                       Field(max_length=MAX_METRIC_ROWS)] = []


class ResultMessage(_Message):
    """A worker's answer for one attempt of one job (or its release unstarted)."""

    protocol: int = PROTOCOL
    job_id: Annotated[str, Field(pattern=_ID)]
    attempt: Annotated[int, Field(ge=1)]
    worker_id: Annotated[str, Field(pattern=_ID)]
    ticket: Annotated[str, Field(pattern=_TICKET)]  # the job's, as handed to this worker
    results: list[ItemResult] = []
    seconds: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.0
    released: bool = False  # the worker gives the job back without evaluating it
    error: Annotated[str | None, Field(max_length=4096)] = None


class Hello(_Message):
    """A worker asking for work (the payload of its long-poll).

    ``results`` are the worker's finished jobs handed back with the poll, so
    that a job costs one query instead of two; each must be the poller's own
    (same ``worker_id``). A result that cannot ride along (no poll is about to
    go) is sent on the result key instead.
    """

    protocol: int = PROTOCOL
    worker_id: Annotated[str, Field(pattern=_ID)]
    host: Annotated[str, Field(max_length=256)] = ""
    pid: int = 0
    processes: Annotated[int, Field(ge=1, le=4096)] = 1
    results: Annotated[list[ResultMessage], Field(max_length=64)] = []

    @model_validator(mode="after")
    def _own_results(self) -> Hello:
        for r in self.results:
            if r.worker_id != self.worker_id:
                raise ValueError(f"result for job {r.job_id} is from worker {r.worker_id!r}, "
                                 f"the poll from {self.worker_id!r}")
        return self


def encode(message: BaseModel) -> bytes:
    """UTF-8 JSON of a message."""
    return message.model_dump_json().encode()


def decode(model: type[M], data: bytes | None) -> M:
    """Parse bytes into `model`, or raise WireError saying why."""
    if data is None:
        raise WireError("empty message")
    if len(data) > MAX_MESSAGE_BYTES:
        raise WireError(f"message of {len(data)} bytes exceeds {MAX_MESSAGE_BYTES}")
    try:
        message = model.model_validate_json(data)
    except ValidationError as err:
        first = err.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "(message)"
        raise WireError(f"invalid {model.__name__}: {where}: {first['msg']}") from None
    if getattr(message, "protocol", PROTOCOL) != PROTOCOL:
        raise WireError(f"protocol {getattr(message, 'protocol', None)} != {PROTOCOL}")
    return message
