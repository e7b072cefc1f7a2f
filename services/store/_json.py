"""JSON text for the store's JSON columns, written by pydantic-core's encoder.

The coordinator stores every individual's genome and per-evaluation metrics
after each generation: about 1,000 JSON values per commit. Python's
``json.dumps`` took 13 ms of the coordinator's CPU for them (CPU the workers
then miss on a 2-core machine); ``pydantic_core.to_json`` (Rust) takes 2.5 ms
and writes the same values: shortest round-trip floats, ``NaN``/``Infinity``
like Python, str keys for int keys. What it cannot encode falls back to
``json.dumps`` (which raises ``TypeError`` as before). Text is read back with
Python's ``json``, so databases written before this change read the same.
"""

from __future__ import annotations

import json
from typing import Any

import pydantic_core

__all__ = ["dumps"]


def dumps(value: Any) -> str:
    """Compact JSON text of `value` (a store JSON column's serializer)."""
    try:
        return pydantic_core.to_json(value, inf_nan_mode="constants").decode()
    except pydantic_core.PydanticSerializationError:
        return json.dumps(value)
