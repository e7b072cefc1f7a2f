"""The text form of a GA individual (EI, IDB): Infotaxis's three model parameters.

``Infotaxis(Df = 0.6567 m^2/s, R = 425 /s, tau = 373.7 s)`` is what a person
reads (``Method.describe``) and what the controller editor takes back: the
names in any order, the units optional, every value a positive finite number.
"""

from __future__ import annotations

import math
import re

__all__ = ["GENE_NAMES", "format_infotaxis_genes", "parse_infotaxis_genes"]

GENE_NAMES = ("Df", "R", "tau")  # diffusivity m²/s, emission rate 1/s, lifetime s
_UNITS = {"Df": "m^2/s", "R": "/s", "tau": "s"}
_TEXT = re.compile(r"^\s*Infotaxis\s*\((?P<args>.*)\)\s*$", re.S)
_ARG = re.compile(r"^\s*(?P<name>\w+)\s*=\s*(?P<value>[^\s,]+)\s*(?P<unit>[^,]*?)\s*$")


def format_infotaxis_genes(genes: list[float]) -> str:
    return "Infotaxis(" + ", ".join(f"{n} = {v:.4g} {_UNITS[n]}"
                                    for n, v in zip(GENE_NAMES, genes, strict=True)) + ")"


def parse_infotaxis_genes(text: str) -> list[float]:
    """[Df, R, tau] from the text form; ValueError naming the parameter otherwise."""
    lines = [ln.split("#", 1)[0] for ln in text.splitlines()]
    body = " ".join(ln for ln in lines if ln.strip())
    m = _TEXT.match(body)
    if m is None:
        raise ValueError("expected one line `Infotaxis(Df = <m^2/s>, R = <1/s>, tau = <s>)`")
    values: dict[str, float] = {}
    for part in m.group("args").split(","):
        a = _ARG.match(part)
        if a is None:
            raise ValueError(f"cannot read {part.strip()!r}: expected `name = number`")
        name = a.group("name")
        if name not in GENE_NAMES:
            raise ValueError(f"unknown parameter {name!r}; allowed: {', '.join(GENE_NAMES)}")
        if name in values:
            raise ValueError(f"parameter {name} is given twice")
        try:
            value = float(a.group("value"))
        except ValueError:
            raise ValueError(f"{name} = {a.group('value')!r} is not a number") from None
        if not math.isfinite(value) or value <= 0:
            raise ValueError(f"{name} = {value} must be a positive finite number")
        values[name] = value
    missing = [n for n in GENE_NAMES if n not in values]
    if missing:
        raise ValueError(f"missing parameter(s): {', '.join(missing)}")
    return [values[n] for n in GENE_NAMES]
