"""How the bench commands print their figures."""

from __future__ import annotations

import json
from typing import Any

import typer

__all__ = ["print_figures"]


def print_figures(result: dict[str, Any], as_json: bool) -> None:
    """One `key value` line per figure (keys aligned), then the JSON line if asked for."""
    width = max(map(len, result), default=0)
    for key, value in result.items():
        typer.echo(f"{key:{width}s} {value}")
    if as_json:
        typer.echo(json.dumps(result))
