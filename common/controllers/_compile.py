"""Compiling an OSL genome into the flat arrays the episode kernel interprets.

A :class:`CompiledController` is data only: an opcode per node (prefix
order), each node's parameters in a fixed per-opcode order, the index of
each function's second child, and ``cont[i]``, the node to run after the
subtree of node ``i`` completes (−1: the tree has finished and restarts at
the root). ``cont`` is static because a prefix tree fixes every node's
parent, so the interpreter needs no stack. A tree with ``Infotaxis()`` nodes
also carries its robot-wide Infotaxis model (``infotaxis``, the float64
:func:`common.infotaxis.model_vector`; empty for trees without one).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from common._memo import by_identity
from common.gp import Genome, PrimitiveSet, osl_primitives, subtree_ends, validate
from common.infotaxis import PlumeModel, model_vector

__all__ = [
    "FUNCTION_OPS",
    "OPCODES",
    "CompiledController",
    "ControllerCompileError",
    "compile_controller",
    "infotaxis_controller",
]

# opcode → (symbol name, parameter names in kernel order)
OPCODES: dict[int, tuple[str, tuple[str, ...]]] = {
    0: ("SO", ()),
    1: ("HSO", ("t",)),
    2: ("Progn", ()),
    3: ("Neighbours", ("nt", "r")),
    10: ("wanderUpwind", ()),
    11: ("wanderCrosswind", ()),
    12: ("wanderDownwind", ()),
    13: ("moveRandom", ("d",)),
    14: ("moveUpwind", ("d",)),
    15: ("spiral", ("dis_inc", "iters", "term", "t")),
    16: ("moveTowards", ("nt", "d", "r")),
    17: ("moveAway", ("nt", "d", "r")),
    18: ("Infotaxis", ()),
}
_LAST_FUNCTION_OP = 3
FUNCTION_OPS = tuple(range(_LAST_FUNCTION_OP + 1))  # SO, HSO, Progn, Neighbours
PROGN_OP = 2
INFOTAXIS_OP = 18
_BY_NAME = {name: (op, params) for op, (name, params) in OPCODES.items()}
N_PARAMS = 4


class ControllerCompileError(ValueError):
    """A genome the episode kernel cannot run (unknown symbol, missing parameter)."""


class CompiledController(NamedTuple):
    """Flat arrays of one controller (numba-compatible)."""

    op: np.ndarray  # int64 [n] opcode per node
    par: np.ndarray  # float64 [n, 4] parameters in OPCODES order, NaN unused
    second: np.ndarray  # int64 [n] first node of a function's second child, −1 for terminals
    cont: np.ndarray  # int64 [n] node to run after the subtree completes, −1 = restart
    infotaxis: np.ndarray = np.zeros(0)  # float64 model_vector of Infotaxis(), or [0]

    @property
    def uses_infotaxis(self) -> bool:
        return bool((self.op == INFOTAXIS_OP).any())


def compile_controller(pset: PrimitiveSet, genome: Genome,
                       infotaxis: PlumeModel | None = None) -> CompiledController:
    """Translate `genome` (of an OSL primitive set) for the episode kernel.

    A genome with ``Infotaxis()`` nodes needs `infotaxis`, the model all of
    them share (thesis 4.4); it is ignored for a genome without one.
    Every evaluation compiles its tree, so the translation is table lookups
    and one numba pass; a genome that fails them goes through
    :func:`_explain`, which names the first node at fault.
    """
    validate(pset, genome)
    ops_of, cols_of = _tables(pset)
    op, cols = ops_of[genome.sym], cols_of[genome.sym]
    wanted = cols >= 0
    par = np.full(cols.shape, np.nan)
    par[wanted] = genome.par[np.nonzero(wanted)[0], cols[wanted]]
    has_infotaxis = bool((op == INFOTAXIS_OP).any())
    if ((op < 0).any() or (cols == _NO_COLUMN).any() or (has_infotaxis and infotaxis is None)
            or not np.isfinite(par[wanted]).all()):
        _explain(pset, genome, infotaxis)
    second, cont = _links(op, genome.sym, pset.arity_array())
    model = np.zeros(0)
    if infotaxis is not None and has_infotaxis:
        try:
            model = model_vector(infotaxis, 0.5)  # Δt is set per instance by run_episode
        except ValueError as err:
            raise ControllerCompileError(str(err)) from None
    return CompiledController(op, par, second, cont, model)


_UNUSED, _NO_COLUMN = -1, -2  # cells of the column table


@by_identity()
def _tables(pset: PrimitiveSet) -> tuple[np.ndarray, np.ndarray]:
    """By symbol id: its opcode (−1: not an odour-search primitive) and the pset
    column of each of its kernel parameters (−1: none, −2: the set has no such
    column)."""
    ops = np.full(len(pset.symbols), -1, dtype=np.int64)
    cols = np.full((len(pset.symbols), N_PARAMS), _UNUSED, dtype=np.int64)
    for s, sym in enumerate(pset.symbols):
        if sym.name in _BY_NAME:
            ops[s], names = _BY_NAME[sym.name]
            for k, name in enumerate(names):
                cols[s, k] = pset.columns.index(name) if name in pset.columns else _NO_COLUMN
    return ops, cols


def _explain(pset: PrimitiveSet, genome: Genome, infotaxis: PlumeModel | None) -> None:
    """Raise ControllerCompileError for the first node the kernel cannot run."""
    for i in range(len(genome)):
        sym = pset.symbols[int(genome.sym[i])]
        if sym.name not in _BY_NAME:
            raise ControllerCompileError(
                f"node {i + 1}: symbol {sym.name!r} is not an odour-search primitive; "
                f"allowed: {sorted(_BY_NAME)}")
        code, names = _BY_NAME[sym.name]
        if code == INFOTAXIS_OP and infotaxis is None:
            raise ControllerCompileError(
                f"node {i + 1}: Infotaxis() needs Infotaxis parameters (Df, R, tau); pass "
                "infotaxis=PlumeModel(...)")
        for name in names:
            value = float(genome.par[i, pset.column(name)]) if name in pset.columns else np.nan
            if not np.isfinite(value):
                raise ControllerCompileError(f"node {i + 1}: {sym.name} has no value for {name}")
    raise AssertionError("_explain found nothing wrong")  # pragma: no cover


@njit(cache=True)
def _links(op: np.ndarray, sym: np.ndarray, arity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``second`` and ``cont`` of a valid prefix tree (see the module's docstring)."""
    ends = subtree_ends(sym, arity)
    n = op.shape[0]
    second = np.full(n, -1, dtype=np.int64)
    cont = np.full(n, -1, dtype=np.int64)
    for i in range(n):  # prefix order: a parent is visited before its children
        if op[i] <= _LAST_FUNCTION_OP:
            first, snd = i + 1, ends[i + 1]
            second[i] = snd
            cont[first] = snd if op[i] == PROGN_OP else cont[i]  # Progn runs its 2nd child next
            cont[snd] = cont[i]
    return second, cont


def infotaxis_controller(model: PlumeModel) -> CompiledController:
    """A robot doing only Infotaxis: the one-node tree ``Infotaxis()``.

    With ``model.update_every_steps = 1`` its map takes every step's
    observation, the classic Infotaxis of EI and IDB (thesis 4.3).
    """
    pset = osl_primitives(infotaxis=True)
    sym = np.array([pset.index("Infotaxis")], dtype=np.int32)
    return compile_controller(pset, Genome(sym, np.full((1, pset.n_columns), np.nan)), model)
