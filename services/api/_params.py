"""Path and query parameters, each bounded: ids and names by length, integers by MAX_INDEX
(so no value overflows the store's 64-bit integers)."""

from __future__ import annotations

from typing import Annotated

from fastapi import Path, Query

from services.api._schemas import MAX_INDEX

__all__ = ["After", "Generation", "GenerationFilter", "Index", "Name", "RunId", "RunIdFilter",
           "ValidationId", "empty_is_none"]

RunId = Annotated[str, Path(min_length=1, max_length=64, description="a run's id")]
ValidationId = Annotated[str, Path(min_length=1, max_length=64)]
Name = Annotated[str, Path(min_length=1, max_length=64, description="a bundled config's name")]
Generation = Annotated[int, Path(ge=0, le=MAX_INDEX)]
Index = Annotated[int, Path(ge=0, le=MAX_INDEX)]
After = Annotated[int, Query(ge=-1, le=MAX_INDEX, description="only generations > after")]
GenerationFilter = Annotated[int | None, Query(ge=0, le=MAX_INDEX)]
RunIdFilter = Annotated[str | None, Query(max_length=64, description="only this run's events "
                                          "(and the worker events)")]


def empty_is_none(value: str | None) -> str | None:
    """A filter given as ``?status=`` (empty) is no filter."""
    return value or None
