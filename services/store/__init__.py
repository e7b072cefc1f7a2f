"""The coordinator's persistence: the :class:`Store` contract and its two implementations.

``open_store("runs.db")`` (SQLite file in WAL mode), ``open_store("postgresql://...")``
(any SQLAlchemy URL) or ``open_store("memory")``. Only the coordinator process
opens a store for writing (see docs/service.md, "One writer"). :func:`transient` tells
an operational fault (locked, full, unreachable: wait it out) from any other error.
"""

from services.store._checks import TAG_PATTERN
from services.store._faults import transient
from services.store._interface import (
    CAMPAIGN_STATUSES,
    FINISHED_STATUSES,
    JOB_STATES,
    MAX_TAGS,
    REQUESTED_STATUSES,
    RUN_STATUSES,
    TRAJECTORY_KINDS,
    CampaignRecord,
    CampaignRunRecord,
    CampaignStatus,
    GenerationRecord,
    IndividualRecord,
    JobRecord,
    JobState,
    RequestedStatus,
    RequestedValidationRecord,
    RunRecord,
    RunStatus,
    Store,
    StoreError,
    TrajectoryKind,
    TrajectoryRecord,
    ValidationRecord,
    WorkerRecord,
)
from services.store._memory import MemoryStore
from services.store._open import open_store, store_url
from services.store._sqlalchemy import SQLAlchemyStore

__all__ = [
    "CAMPAIGN_STATUSES",
    "FINISHED_STATUSES",
    "JOB_STATES",
    "MAX_TAGS",
    "REQUESTED_STATUSES",
    "RUN_STATUSES",
    "TAG_PATTERN",
    "TRAJECTORY_KINDS",
    "CampaignRecord",
    "CampaignRunRecord",
    "CampaignStatus",
    "GenerationRecord",
    "IndividualRecord",
    "JobRecord",
    "JobState",
    "MemoryStore",
    "RequestedStatus",
    "RequestedValidationRecord",
    "RunRecord",
    "RunStatus",
    "SQLAlchemyStore",
    "Store",
    "StoreError",
    "TrajectoryKind",
    "TrajectoryRecord",
    "ValidationRecord",
    "WorkerRecord",
    "open_store",
    "store_url",
    "transient",
]
