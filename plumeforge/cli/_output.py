"""How the commands print their figures and validations."""

from __future__ import annotations

import json
from typing import Any

import typer

__all__ = ["print_figures", "validation_text"]


def print_figures(result: dict[str, Any], as_json: bool) -> None:
    """One `key value` line per figure (keys aligned), then the JSON line if asked for."""
    width = max(map(len, result), default=0)
    for key, value in result.items():
        typer.echo(f"{key:{width}s} {value}")
    if as_json:
        typer.echo(json.dumps(result))


def validation_text(summary: dict[str, Any]) -> str:
    """"success rate 80.0% on 30 instance(s), median duration 212.5 s" (the duration only
    when a search succeeded)."""
    duration = summary.get("median_duration_s")
    return (f"success rate {summary['success_rate']:.1%} on {summary['instances']} "
            "instance(s)" + (f", median duration {duration:.1f} s" if duration is not None
                             else ", no successful search"))
