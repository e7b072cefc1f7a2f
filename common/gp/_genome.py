"""The genome: a prefix-order array of nodes (main symbol + typed parameters).

Stored as two arrays so numba kernels use it directly: ``sym`` (symbol ids,
prefix order) and ``par`` (one row per node, one column per parameter name,
NaN where unused). The JSON form names symbols, parameters and categories, so
a person can edit it and :func:`genome_from_json` re-validates it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from common.gp._kernels import is_valid_prefix, node_depths
from common.gp._primitives import PrimitiveSet

__all__ = [
    "Genome",
    "GenomeError",
    "Node",
    "depth",
    "genome_from_json",
    "genome_from_nodes",
    "genome_nodes",
    "genome_to_json",
    "params_matrix",
    "validate",
]

ParamValue = float | int | str


class GenomeError(ValueError):
    """A genome that does not describe a valid tree of its primitive set."""


@dataclass(frozen=True, eq=False)
class Genome:
    """Immutable tree in prefix order. ``len(genome)`` is its size in nodes."""

    sym: npt.NDArray[np.int32]
    par: npt.NDArray[np.float64]

    def __post_init__(self) -> None:
        sym = np.ascontiguousarray(self.sym, dtype=np.int32)
        par = np.ascontiguousarray(self.par, dtype=np.float64)
        if par.ndim != 2 or par.shape[0] != sym.shape[0]:
            raise GenomeError(f"par shape {par.shape} does not match {sym.shape[0]} nodes")
        sym.flags.writeable = False
        par.flags.writeable = False
        object.__setattr__(self, "sym", sym)
        object.__setattr__(self, "par", par)

    def __len__(self) -> int:
        return int(self.sym.shape[0])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Genome):
            return NotImplemented
        return bool(np.array_equal(self.sym, other.sym)
                    and np.array_equal(self.par, other.par, equal_nan=True))

    def __hash__(self) -> int:
        return hash((self.sym.tobytes(), np.nan_to_num(self.par, nan=-7.77e300).tobytes()))

    @property
    def size(self) -> int:
        """Number of nodes (the bloat measure of thesis 3.2.2.2)."""
        return len(self)


@dataclass(frozen=True)
class Node:
    """One node in readable form: main symbol and named parameter values."""

    symbol: str
    params: dict[str, ParamValue]


def depth(pset: PrimitiveSet, genome: Genome) -> int:
    """Depth of the tree (root alone = 0)."""
    return int(node_depths(genome.sym, pset.arity_array()).max())


def params_matrix(pset: PrimitiveSet, sym: Any, values: Any) -> npt.NDArray[np.float64]:
    """The ``par`` matrix of the nodes ``sym`` (one tree, or several back to back) from
    the values of the cells their symbols use, row by row, as the compact forms store
    them (payloads, engine states); NaN elsewhere. GenomeError when ``sym`` is empty or
    holds an id outside the set, or ``values`` has the wrong count."""
    ids = np.asarray(sym, dtype=np.int32)
    n_sym = len(pset.symbols)
    if ids.ndim != 1 or ids.size == 0 or ids.min() < 0 or ids.max() >= n_sym:
        raise GenomeError(f"sym must be a non-empty list of symbol ids in [0, {n_sym})")
    used = pset.used_columns()[ids]
    vals = np.asarray(values, dtype=np.float64)
    if vals.shape != (int(used.sum()),):
        raise GenomeError(f"{vals.size} parameter values, the symbols use {int(used.sum())}")
    par = np.full(used.shape, np.nan)
    par[used] = vals
    return par


def validate(pset: PrimitiveSet, genome: Genome) -> None:
    """Raise GenomeError unless ``genome`` is one well-formed tree of ``pset``."""
    n_sym = len(pset.symbols)
    if genome.par.shape[1] != pset.n_columns:
        raise GenomeError(f"par has {genome.par.shape[1]} columns, {pset.name} needs "
                          f"{pset.n_columns}")
    if len(genome) == 0 or genome.sym.min() < 0 or genome.sym.max() >= n_sym:
        raise GenomeError(f"symbol ids must be in [0, {n_sym}) and the tree non-empty")
    if not is_valid_prefix(genome.sym, pset.arity_array()):
        raise GenomeError("prefix string does not parse into one tree "
                          "(missing or spare genes)")
    # vectorised: every evaluation validates its genome, so this must cost microseconds
    filled = ~np.isnan(genome.par)
    wrong = filled != pset.used_columns()[genome.sym]
    if wrong.any():
        i, c = (int(v) for v in np.argwhere(wrong)[0])
        name = pset.symbols[int(genome.sym[i])].name
        raise GenomeError(f"node {i} ({name}): parameter {pset.columns[c]!r} "
                          f"{'unexpected' if filled[i, c] else 'missing'}")
    infinite = np.isinf(genome.par)  # a filled cell that is not finite
    if infinite.any():
        i, c = (int(v) for v in np.argwhere(infinite)[0])
        raise GenomeError(f"node {i}: parameter {pset.columns[c]!r} is not finite")


def genome_nodes(pset: PrimitiveSet, genome: Genome) -> list[Node]:
    """The genome as a list of readable nodes in prefix order."""
    out = []
    for i, s in enumerate(genome.sym):
        sym = pset.symbols[int(s)]
        params: dict[str, ParamValue] = {}
        for p, c in zip(sym.params, pset.symbol_columns(int(s)), strict=True):
            v = float(genome.par[i, c])
            if p.kind == "categorical":
                params[p.name] = str((p.choices or ())[int(v)])
            elif p.kind == "integer":
                params[p.name] = int(v)
            else:
                params[p.name] = v
        out.append(Node(sym.name, params))
    return out


def genome_from_nodes(pset: PrimitiveSet, nodes: list[Node]) -> Genome:
    """Build and validate a genome from readable nodes (errors name node and field)."""
    sym = np.empty(len(nodes), dtype=np.int32)
    par = np.full((len(nodes), pset.n_columns), np.nan)
    for i, node in enumerate(nodes):
        try:
            s = pset.index(node.symbol)
        except ValueError as exc:
            raise GenomeError(f"node {i}: {exc}") from None
        sym[i] = s
        spec = pset.symbols[s]
        expected = {p.name for p in spec.params}
        if set(node.params) != expected:
            raise GenomeError(f"node {i} ({spec.name}): parameters {sorted(node.params)} "
                              f"given, {sorted(expected)} required")
        for p in spec.params:
            par[i, pset.column(p.name)] = _encode(i, spec.name, p, node.params[p.name])
    genome = Genome(sym, par)
    validate(pset, genome)
    return genome


def _encode(i: int, sym_name: str, p: Any, value: ParamValue) -> float:
    where = f"node {i} ({sym_name}) parameter {p.name!r}"
    if p.kind == "categorical":
        if value not in p.choices:
            raise GenomeError(f"{where}: {value!r} not in {list(p.choices)}")
        return float(p.choices.index(value))
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise GenomeError(f"{where}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise GenomeError(f"{where}: {value!r} is not finite")
    if p.kind == "integer" and not float(value).is_integer():
        raise GenomeError(f"{where}: expected an integer, got {value!r}")
    return float(value)


def genome_to_json(pset: PrimitiveSet, genome: Genome) -> dict[str, Any]:
    """JSON-ready dict ``{"primitive_set": name, "nodes": [{"symbol", "params"}]}``."""
    return {
        "primitive_set": pset.name,
        "nodes": [{"symbol": n.symbol, "params": n.params} for n in genome_nodes(pset, genome)],
    }


def genome_from_json(pset: PrimitiveSet, data: dict[str, Any]) -> Genome:
    """Inverse of :func:`genome_to_json`; validates symbols, parameters and shape."""
    if data.get("primitive_set") != pset.name:
        raise GenomeError(f"genome is for primitive set {data.get('primitive_set')!r}, "
                          f"not {pset.name!r}")
    try:
        nodes = [Node(str(n["symbol"]), dict(n.get("params", {}))) for n in data["nodes"]]
    except (KeyError, TypeError) as exc:
        raise GenomeError(f"malformed genome JSON: {exc}") from None
    return genome_from_nodes(pset, nodes)
