"""Numbered pseudo-code in the thesis's style (Algorithms 4.1–4.9, 6.1–6.9).

``if`` symbols print ``if P(...) then`` / ``else`` with their branches one
level deeper; Progn prints its children one after the other at its own
level; other symbols print as calls, with parameters by name
(``moveUpwind(d = 0.5)``) and any children one level deeper. The spiral's
``term``/``t`` pair reads as the thesis writes it: ``term = PL(t = 30)``.
Each level indents two spaces after the line number.
"""

from __future__ import annotations

from common.gp._genome import Genome
from common.gp._kernels import subtree_ends
from common.gp._primitives import ParamSpec, PrimitiveSet

__all__ = ["format_call", "render"]


def _fmt(p: ParamSpec, v: float) -> str:
    if p.kind == "categorical":
        return str((p.choices or ())[int(v)])
    if p.kind == "integer" or (p.integral_display() and float(v).is_integer()):
        return str(int(v))
    return repr(round(float(v), 3))


def format_call(pset: PrimitiveSet, genome: Genome, i: int) -> str:
    """Node ``i`` as ``name(param = value, ...)``."""
    sym = pset.symbols[int(genome.sym[i])]
    cols = pset.symbol_columns(int(genome.sym[i]))
    values = {p.name: (p, float(genome.par[i, c])) for p, c in zip(sym.params, cols, strict=True)}
    parts = []
    for name, (p, v) in values.items():
        if name == "t" and "term" in values:
            continue
        text = _fmt(p, v)
        if name == "term" and "t" in values:
            tp, tv = values["t"]
            text = {"C": "C", "SO": "SO()"}.get(text, f"{text}(t = {_fmt(tp, tv)})")
        parts.append(f"{name} = {text}")
    return f"{sym.name}({', '.join(parts)})"


def render(pset: PrimitiveSet, genome: Genome) -> str:
    """The tree as numbered pseudo-code lines joined by newlines."""
    ends = subtree_ends(genome.sym, pset.arity_array())
    lines: list[tuple[int, str]] = []

    def walk(i: int, level: int) -> None:
        sym = pset.symbols[int(genome.sym[i])]
        children = []
        j = i + 1
        for _ in range(sym.arity):
            children.append(j)
            j = int(ends[j])
        if sym.style == "seq":
            for ch in children:
                walk(ch, level)
        elif sym.style == "if":
            lines.append((level, f"if {format_call(pset, genome, i)} then"))
            walk(children[0], level + 1)
            lines.append((level, "else"))
            walk(children[1], level + 1)
        else:
            lines.append((level, format_call(pset, genome, i)))
            for ch in children:
                walk(ch, level + 1)

    walk(0, 0)
    return "\n".join(f"{n} {'  ' * level}{text}" for n, (level, text) in enumerate(lines, 1))
