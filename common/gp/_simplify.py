"""Intron removal that never changes behaviour (thesis 4.4.2, 6.2: "removal of introns").

Rules, applied until nothing changes:

* an ``if`` whose two branches are equal is replaced by that branch;
* an ``if`` whose condition (same symbol, same parameters) was already
  tested on the way down, with no action executed since, is replaced by the
  branch the earlier test selected — the other branch can never run.
  Conditions are perceptions read without time passing, and every subtree
  executes at least one action, so a test's outcome is known in both
  branches of the test and in the first child of a Progn below it, but not
  after a Progn's first child has run;
* a child a symbol never evaluates (``ignored_children``, e.g. the right
  subtree of the regression ``sin``) shrinks to the set's first
  parameterless terminal.
"""

from __future__ import annotations

import math

import numpy as np

from common.gp._genome import Genome
from common.gp._primitives import PrimitiveSet

__all__ = ["simplify"]

_Tree = tuple[int, tuple[float | None, ...], tuple["_Tree", ...]]
_Facts = dict[tuple[int, tuple[float | None, ...]], bool]


def _to_tree(pset: PrimitiveSet, g: Genome) -> _Tree:
    pos = 0

    def build() -> _Tree:
        nonlocal pos
        i = pos
        pos += 1
        s = int(g.sym[i])
        row = tuple(None if math.isnan(v) else float(v) for v in g.par[i])
        return (s, row, tuple(build() for _ in range(pset.symbols[s].arity)))

    return build()


def _flatten(tree: _Tree, syms: list[int], rows: list[tuple[float | None, ...]]) -> None:
    syms.append(tree[0])
    rows.append(tree[1])
    for child in tree[2]:
        _flatten(child, syms, rows)


def _leaf(pset: PrimitiveSet) -> _Tree:
    n_f = len(pset.functions)
    for k, t in enumerate(pset.terminals):
        if not t.params:
            return (n_f + k, (None,) * pset.n_columns, ())
    raise ValueError(f"{pset.name} has no parameterless terminal to stand in for an intron")


def _simp(pset: PrimitiveSet, node: _Tree, facts: _Facts) -> _Tree:
    s, row, children = node
    sym = pset.symbols[s]
    if sym.style == "if":
        key = (s, row)
        if key in facts:
            return _simp(pset, children[0] if facts[key] else children[1], facts)
        then = _simp(pset, children[0], {**facts, key: True})
        other = _simp(pset, children[1], {**facts, key: False})
        return then if then == other else (s, row, (then, other))
    if sym.style == "seq":
        new = [_simp(pset, children[0], facts)]
        new += [_simp(pset, ch, {}) for ch in children[1:]]  # an action ran in between
        return (s, row, tuple(new))
    new = []
    for k, ch in enumerate(children):
        new.append(_leaf(pset) if k in sym.ignored_children else _simp(pset, ch, facts))
    return (s, row, tuple(new))


def simplify(pset: PrimitiveSet, genome: Genome) -> Genome:
    """An equivalent, usually smaller tree with introns removed."""
    tree = _to_tree(pset, genome)
    while True:
        new = _simp(pset, tree, {})
        if new == tree:
            break
        tree = new
    syms: list[int] = []
    rows: list[tuple[float | None, ...]] = []
    _flatten(tree, syms, rows)
    par = np.array([[np.nan if v is None else v for v in r] for r in rows],
                   dtype=np.float64).reshape(len(syms), pset.n_columns)
    return Genome(np.array(syms, dtype=np.int32), par)
