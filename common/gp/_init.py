"""Ramped half-and-half initialisation (Koza 1992; thesis Table 3.1: depths 2..6)."""

from __future__ import annotations

from typing import Literal

import numpy as np

from common.gp._genome import Genome
from common.gp._primitives import PrimitiveSet

__all__ = ["ramped_half_and_half", "random_tree"]

Method = Literal["grow", "full"]


def random_tree(pset: PrimitiveSet, rng: np.random.Generator, max_depth: int,
                method: Method) -> Genome:
    """One random tree of depth ≤ ``max_depth`` (exactly ``max_depth`` for ``full``).

    The root is always a function (so depth ≥ 1); below it ``grow`` draws
    uniformly from all symbols and ``full`` only from functions, until the
    depth limit forces terminals.
    """
    if max_depth < 1:
        raise ValueError(f"max_depth must be >= 1, got {max_depth}")
    n_f, n_all = len(pset.functions), len(pset.symbols)
    syms: list[int] = []
    rows: list[np.ndarray] = []
    stack = [0]  # depths of the slots still to fill, in prefix order
    while stack:
        d = stack.pop()
        if d == max_depth:
            s = n_f + int(rng.integers(n_all - n_f))
        elif d == 0 or method == "full":
            s = int(rng.integers(n_f))
        else:
            s = int(rng.integers(n_all))
        syms.append(s)
        rows.append(pset.draw_params(rng, s))
        stack.extend([d + 1] * pset.symbols[s].arity)
    par = np.array(rows).reshape(len(syms), pset.n_columns)
    return Genome(np.array(syms, dtype=np.int32), par)


def ramped_half_and_half(pset: PrimitiveSet, rng: np.random.Generator, n: int,
                         min_depth: int = 2, max_depth: int = 6) -> list[Genome]:
    """``n`` trees cycling through depths ``min_depth..max_depth``, full and grow in turn.

    Tree ``i`` has depth limit ``min_depth + i mod k`` (k depths) and uses
    ``full`` on even rounds of the cycle, ``grow`` on odd ones, so any ``n``
    is spread as evenly as possible over the ten (depth, method) cells.
    Duplicates are kept (the thesis does not say it removes them).
    """
    k = max_depth - min_depth + 1
    out = []
    for i in range(n):
        method: Method = "full" if (i // k) % 2 == 0 else "grow"
        out.append(random_tree(pset, rng, min_depth + i % k, method))
    return out
