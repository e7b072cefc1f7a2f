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

from common.gp import Genome, PrimitiveSet, osl_primitives, validate
from common.gp._kernels import subtree_ends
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
FUNCTION_OPS = (0, 1, 2, 3)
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
    """
    validate(pset, genome)
    n = len(genome)
    op = np.empty(n, dtype=np.int64)
    par = np.full((n, N_PARAMS), np.nan)
    for i in range(n):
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
        op[i] = code
        for k, name in enumerate(names):
            value = float(genome.par[i, pset.column(name)])
            if not np.isfinite(value):
                raise ControllerCompileError(f"node {i + 1}: {sym.name} has no value for {name}")
            par[i, k] = value
    ends = subtree_ends(genome.sym, pset.arity_array())
    second = np.full(n, -1, dtype=np.int64)
    cont = np.full(n, -1, dtype=np.int64)
    for i in range(n):  # prefix order: a parent is visited before its children
        if op[i] in FUNCTION_OPS:
            first, snd = i + 1, int(ends[i + 1])
            second[i] = snd
            cont[first] = snd if op[i] == 2 else cont[i]  # Progn runs its second child next
            cont[snd] = cont[i]
    model = np.zeros(0)
    if infotaxis is not None and (op == INFOTAXIS_OP).any():
        try:
            model = model_vector(infotaxis, 0.5)  # Δt is set per instance by run_episode
        except ValueError as err:
            raise ControllerCompileError(str(err)) from None
    return CompiledController(op, par, second, cont, model)


def infotaxis_controller(model: PlumeModel) -> CompiledController:
    """A robot doing only Infotaxis: the one-node tree ``Infotaxis()``.

    With ``model.update_every_steps = 1`` its map takes every step's
    observation, the classic Infotaxis of EI and IDB (thesis 4.3).
    """
    pset = osl_primitives(infotaxis=True)
    sym = np.array([pset.index("Infotaxis")], dtype=np.int32)
    return compile_controller(pset, Genome(sym, np.full((1, pset.n_columns), np.nan)), model)
