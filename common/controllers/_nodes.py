"""From a parsed call to a genome node: symbol lookup and parameter encoding.

Values are checked against the symbol's :class:`ParamSpec` the way the GP
engine stores them: categorical values become the index of their category,
numbers may lie outside the drawing domain (chapter-4 mutation does not
clamp, so a person may set ``iters = 4`` or ``d = -0.105`` too) but must be
finite, and integer parameters must be whole numbers. Every message says
what is allowed, because the reader is a person editing a file.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable
from typing import Literal, NoReturn

import numpy as np
import numpy.typing as npt

from common.controllers._statements import Call, ControllerSyntaxError, Number
from common.gp import ParamSpec, PrimitiveSet, Symbol

__all__ = ["TERM_WITHOUT_T", "Role", "describe", "node_row"]

Role = Literal["condition", "action"]
_Fail = Callable[[str], NoReturn]

# Spiral terminations that read no time threshold; render prints them bare.
TERM_WITHOUT_T = ("C", "SO")


def describe(p: ParamSpec) -> str:
    """What a value of ``p`` may be, for error messages."""
    if p.kind == "categorical":
        return "one of " + ", ".join(str(c) for c in p.choices or ())
    usual = (", ".join(_num(float(v)) for v in p.choices) if p.choices
             else f"[{_num(p.low)}, {_num(p.high)}]")
    kind = "a whole number" if p.kind == "integer" else "a finite number"
    return f"{kind} (usually {usual}; values outside that are allowed)"


def _num(v: float) -> str:
    return str(int(v)) if v.is_integer() else repr(v)


def _names(symbols: tuple[Symbol, ...]) -> str:
    return ", ".join(s.name for s in symbols)


def _lookup(pset: PrimitiveSet, call: Call, role: Role, source: str, line: int) -> int:
    conds = tuple(s for s in pset.symbols if s.style == "if")
    actions = tuple(s for s in pset.symbols if s.style == "call")
    names = [s.name for s in pset.symbols]
    if call.name not in names:
        close = difflib.get_close_matches(call.name.lower(), [n.lower() for n in names], 1)
        hint = f" (did you mean {names[[n.lower() for n in names].index(close[0])]}?)" \
            if close else ""
        raise ControllerSyntaxError(
            source, line, f"unknown primitive {call.name!r}{hint}; {pset.name} has the "
            f"actions {_names(actions)} and the conditions {_names(conds)}")
    sym_id = names.index(call.name)
    sym = pset.symbols[sym_id]
    if sym.style == "seq":
        raise ControllerSyntaxError(
            source, line, f"{sym.name} is not written out: put the statements it runs one "
            "after another at the same indentation")
    if role == "condition" and sym.style != "if":
        raise ControllerSyntaxError(
            source, line, f"{sym.name} is not a condition; after 'if' write one of "
            f"{_names(conds)}")
    if role == "action" and sym.style == "if":
        raise ControllerSyntaxError(
            source, line, f"{sym.name} is a condition: write 'if {sym.name}(...) then', an "
            "indented block, 'else' and another indented block")
    return sym_id


def _encode(p: ParamSpec, value: Number | Call, where: str, fail: _Fail) -> float:
    """The matrix encoding of one written value (category index or the number)."""
    shown = value.text if isinstance(value, Number) else value.name
    if p.kind == "categorical":
        choices = [str(c) for c in p.choices or ()]
        if not isinstance(value, Call) or value.name not in choices:
            fail(f"{where} = {shown} is not allowed; {p.name} is {describe(p)}")
        if value.args or value.parens:
            fail(f"{where} = {value.name}(...): write the category bare, {p.name} = {value.name}")
        return float(choices.index(value.name))
    if not isinstance(value, Number):
        fail(f"{where} = {shown} is not a number; {p.name} is {describe(p)}")
    if not math.isfinite(value.value):
        fail(f"{where} = {shown} is not finite; {p.name} is {describe(p)}")
    if p.kind == "integer" and not value.value.is_integer():
        fail(f"{where} = {shown} is not a whole number; {p.name} is {describe(p)}")
    return float(value.value)


def _signature(sym: Symbol) -> str:
    names = [p.name for p in sym.params]
    if _has_term(sym):
        names.remove("t")
        names[names.index("term")] = "term = C | SO() | PL(t = ...) | HSO(t = ...)"
    return f"{sym.name}({', '.join(names)})" if names else f"{sym.name}() (no parameters)"


def _has_term(sym: Symbol) -> bool:
    return {"term", "t"} <= {p.name for p in sym.params}


def _unfold_term(sym: Symbol, values: dict[str, Number | Call], fail: _Fail) -> None:
    """Turn ``term = PL(t = 30)`` into ``term = PL`` plus ``t = 30`` (in place).

    ``C`` and ``SO`` read no threshold, so ``t`` gets the first value of its
    domain: the genome stays complete and render → parse is exact.
    """
    term = values.get("term")
    if not _has_term(sym) or not isinstance(term, Call):
        return
    t_spec = sym.param("t")
    if term.name not in [str(c) for c in sym.param("term").choices or ()]:
        fail(f"{sym.name}: term = {term.name} is not allowed; term is one of "
             "C, SO(), PL(t = ...), HSO(t = ...)")
    if set(term.args) - {"t"}:
        fail(f"{term.name}(...) takes only t, as in term = {term.name}(t = 30)")
    if term.name in TERM_WITHOUT_T:
        if "t" in term.args or "t" in values:
            fail(f"term = {term.name} reads no time threshold; write term = "
                 f"{'C' if term.name == 'C' else 'SO()'} without t")
        first = float(t_spec.choices[0]) if t_spec.choices else t_spec.low
        values["t"] = Number(first, _num(first))
    elif "t" in term.args:
        if "t" in values:
            fail("t is given twice: inside term = ...(t = ...) and on its own")
        values["t"] = term.args["t"]
    elif "t" not in values:
        fail(f"term = {term.name} needs a time threshold: write term = {term.name}(t = 30); "
             f"t, in seconds, is {describe(t_spec)}")
    values["term"] = Call(term.name, parens=False)


def node_row(pset: PrimitiveSet, call: Call, role: Role, source: str,
             line: int) -> tuple[int, npt.NDArray[np.float64]]:
    """Symbol id and parameter row (NaN where unused) of one written call."""
    sym_id = _lookup(pset, call, role, source, line)
    sym = pset.symbols[sym_id]

    def fail(problem: str) -> NoReturn:
        raise ControllerSyntaxError(source, line, problem)

    values = dict(call.args)
    _unfold_term(sym, values, fail)
    specs = {p.name: p for p in sym.params}
    for name in values:
        if name not in specs:
            fail(f"{sym.name} has no parameter {name!r}; it is written {_signature(sym)}")
    missing = [p for p in sym.params if p.name not in values]
    if _has_term(sym) and "term" not in values:
        missing = [p for p in missing if p.name != "t"]  # t is written inside term
    if missing:
        needs = "; ".join(f"{p.name} is {describe(p)}" for p in missing)
        fail(f"{sym.name} is missing {', '.join(p.name for p in missing)} "
             f"(written {_signature(sym)}); {needs}")
    row = np.full(pset.n_columns, np.nan)
    for p in sym.params:
        row[pset.column(p.name)] = _encode(p, values[p.name], f"{sym.name}: {p.name}", fail)
    return sym_id, row
