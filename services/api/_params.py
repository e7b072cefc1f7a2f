"""Path and query parameters, each bounded: ids and names by length, integers by MAX_INDEX
(so no value overflows the store's 64-bit integers), filters of a fixed set of values by
their enum (an empty value: no filter)."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import Path, Query

from services.api._schemas import MAX_INDEX
from services.store import (
    CAMPAIGN_STATUSES,
    RUN_STATUSES,
    CampaignStatus,
    RunStatus,
    TrajectoryKind,
)

__all__ = ["After", "CampaignStatusFilter", "Generation", "GenerationFilter", "Index",
           "KindFilter", "Name", "RunId", "RunIdFilter", "RunStatusFilter", "ValidationId",
           "empty_is_none"]

RunId = Annotated[str, Path(min_length=1, max_length=64, description="a run's id")]
ValidationId = Annotated[str, Path(min_length=1, max_length=64)]
Name = Annotated[str, Path(min_length=1, max_length=64, description="a bundled config's name")]
Generation = Annotated[int, Path(ge=0, le=MAX_INDEX)]
Index = Annotated[int, Path(ge=0, le=MAX_INDEX)]
After = Annotated[int, Query(ge=-1, le=MAX_INDEX, description="only generations > after")]
GenerationFilter = Annotated[int | None, Query(ge=0, le=MAX_INDEX)]
RunIdFilter = Annotated[str | None, Query(max_length=64, description="only this run's events "
                                          "(and the worker events)")]
RunStatusFilter = Annotated[Literal["", RunStatus] | None, Query(
    description=f"one of {', '.join(RUN_STATUSES)}; empty or absent: every run")]
CampaignStatusFilter = Annotated[Literal["", CampaignStatus] | None, Query(
    description=f"one of {', '.join(CAMPAIGN_STATUSES)}; empty or absent: every campaign")]
KindFilter = Annotated[Literal["", TrajectoryKind] | None, Query(
    description="best or validation; empty or absent: both")]


def empty_is_none(value: str | None) -> str | None:
    """A filter given as ``?status=`` (empty) is no filter."""
    return value or None
