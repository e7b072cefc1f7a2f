"""Primitive sets as data: symbols, arities and typed parameter domains.

The OSL set, the symbolic-regression set and the ant set are three instances
of :class:`PrimitiveSet`; every operator reads only this table, so adding a
primitive never touches an operator.

Parameters live in a genome's ``(n_nodes, n_columns)`` float matrix. A column
is a parameter *name* shared by every symbol of the set that declares it, so
"the parameters two nodes have in common" (the extended GSynGP merge, thesis
3.1) is simply "the columns both rows fill". Unused cells hold NaN;
categorical values are stored as the index of the category.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np
import numpy.typing as npt

ParamKind = Literal["categorical", "integer", "real"]
Style = Literal["if", "seq", "call"]

__all__ = ["ParamKind", "ParamSpec", "PrimitiveSet", "Style", "Symbol"]


@dataclass(frozen=True)
class ParamSpec:
    """One typed parameter of a symbol.

    ``choices`` is the finite set initial values (and uniform redraws) come
    from; without it, numeric values are drawn uniformly in ``[low, high]``.
    Numeric values may leave the domain by Gaussian mutation (thesis 4.2: no
    clamping), so the domain constrains drawing, not validation.
    """

    name: str
    kind: ParamKind
    choices: tuple[float | str, ...] | None = None
    low: float = 0.0
    high: float = 1.0

    def __post_init__(self) -> None:
        if self.kind == "categorical" and not self.choices:
            raise ValueError(f"categorical parameter {self.name!r} needs choices")
        if self.choices is None and not self.low <= self.high:
            raise ValueError(f"parameter {self.name!r}: low {self.low} > high {self.high}")

    @property
    def width(self) -> float:
        """Domain width, the scale of chapter-3 Gaussian mutation (σ = 10 % of it)."""
        if self.kind == "categorical":
            return float(len(self.choices or ()))
        if self.choices is not None:
            vals = [float(v) for v in self.choices]
            return max(vals) - min(vals)
        return self.high - self.low

    def draw(self, rng: np.random.Generator) -> float:
        """A uniform draw from the domain, in matrix encoding."""
        if self.kind == "categorical":
            return float(rng.integers(len(self.choices or ())))
        if self.choices is not None:
            return float(self.choices[int(rng.integers(len(self.choices)))])
        if self.kind == "integer":
            return float(rng.integers(int(self.low), int(self.high) + 1))
        return float(rng.uniform(self.low, self.high))

    def integral_display(self) -> bool:
        """True when every domain value is integral, so 5.0 prints as ``5``."""
        if self.kind == "integer":
            return True
        if self.kind == "categorical":
            return False
        vals = [float(v) for v in self.choices] if self.choices else [self.low, self.high]
        return all(float(v).is_integer() for v in vals)


@dataclass(frozen=True)
class Symbol:
    """A main symbol: name, arity, parameters and how it reads as pseudo-code.

    ``style`` is ``"if"`` for perceptions (true → first child, else second),
    ``"seq"`` for Progn and ``"call"`` for everything else.
    ``ignored_children`` lists children never evaluated (the right subtree of
    the thesis's binary ``sin``/``cos``/``exp``/``lnmod``), which
    :func:`simplify` may shrink to one terminal.
    """

    name: str
    arity: int
    params: tuple[ParamSpec, ...] = ()
    style: Style = "call"
    ignored_children: tuple[int, ...] = ()

    def param(self, name: str) -> ParamSpec:
        """The parameter spec called ``name`` (KeyError naming the allowed ones)."""
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(f"{self.name} has no parameter {name!r}; it takes "
                       f"{[p.name for p in self.params]}")


@dataclass(frozen=True)
class PrimitiveSet:
    """Function and terminal symbols of one problem, plus derived lookup arrays."""

    name: str
    functions: tuple[Symbol, ...]
    terminals: tuple[Symbol, ...]
    columns: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        if not self.functions or not self.terminals:
            raise ValueError(f"primitive set {self.name!r} needs functions and terminals")
        names = [s.name for s in self.symbols]
        if len(set(names)) != len(names):
            raise ValueError(f"primitive set {self.name!r} has duplicate symbol names")
        if any(s.arity < 1 for s in self.functions) or any(s.arity for s in self.terminals):
            raise ValueError("functions need arity >= 1 and terminals arity 0")
        kinds: dict[str, ParamKind] = {}
        for sym in self.symbols:
            for p in sym.params:
                if kinds.setdefault(p.name, p.kind) != p.kind:
                    raise ValueError(f"parameter {p.name!r} has two kinds in {self.name!r}")
        object.__setattr__(self, "columns", tuple(kinds))

    @cached_property
    def symbols(self) -> tuple[Symbol, ...]:
        """All symbols; a symbol's id is its index here (functions first)."""
        return self.functions + self.terminals

    def alternatives(self, sym_id: int) -> tuple[int, ...]:
        """Other symbols of the same arity: the choices of a symbol mutation."""
        return self._alternatives[sym_id]

    @cached_property
    def _alternatives(self) -> tuple[tuple[int, ...], ...]:
        syms = self.symbols
        return tuple(tuple(k for k, o in enumerate(syms) if o.arity == s.arity and k != i)
                     for i, s in enumerate(syms))

    @property
    def n_columns(self) -> int:
        """Width of a genome's parameter matrix."""
        return len(self.columns)

    def index(self, name: str) -> int:
        """Symbol id of ``name``; ValueError listing the set's symbols otherwise."""
        for i, s in enumerate(self.symbols):
            if s.name == name:
                return i
        raise ValueError(f"unknown symbol {name!r} in primitive set {self.name!r}; "
                         f"allowed: {[s.name for s in self.symbols]}")

    def column(self, param: str) -> int:
        """Matrix column of the parameter called ``param``."""
        return self.columns.index(param)

    def symbol_columns(self, sym_id: int) -> tuple[int, ...]:
        """Columns filled by ``sym_id``, in the symbol's parameter order."""
        return self._symbol_columns[sym_id]

    def arity_array(self) -> npt.NDArray[np.int32]:
        """Arity by symbol id, for the numba kernels (shared, read-only)."""
        return self._arity

    @cached_property
    def _arity(self) -> npt.NDArray[np.int32]:
        arr = np.array([s.arity for s in self.symbols], dtype=np.int32)
        arr.flags.writeable = False
        return arr

    def categorical_columns(self) -> npt.NDArray[np.bool_]:
        """True for columns holding category indices (merged by k = 1, not by mean)."""
        return self._categorical

    @cached_property
    def _categorical(self) -> npt.NDArray[np.bool_]:
        kinds = {p.name: p.kind for s in self.symbols for p in s.params}
        arr = np.array([kinds[c] == "categorical" for c in self.columns], dtype=np.bool_)
        arr.flags.writeable = False
        return arr

    def used_columns(self) -> npt.NDArray[np.bool_]:
        """[n_symbols, n_columns]: True where a symbol has that parameter."""
        return self._used

    @cached_property
    def _used(self) -> npt.NDArray[np.bool_]:
        arr = np.zeros((len(self.symbols), self.n_columns), dtype=np.bool_)
        for k, cols in enumerate(self._symbol_columns):
            arr[k, list(cols)] = True
        arr.flags.writeable = False
        return arr

    @cached_property
    def _symbol_columns(self) -> tuple[tuple[int, ...], ...]:
        return tuple(tuple(self.columns.index(p.name) for p in s.params) for s in self.symbols)

    def draw_params(self, rng: np.random.Generator, sym_id: int) -> npt.NDArray[np.float64]:
        """A parameter row for a fresh node of ``sym_id`` (NaN where unused)."""
        row = np.full(self.n_columns, np.nan)
        for p in self.symbols[sym_id].params:
            row[self.columns.index(p.name)] = p.draw(rng)
        return row
