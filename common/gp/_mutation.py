"""Node mutation, in the chapter-3 and chapter-4 variants of the thesis.

A node is picked uniformly. If it has parameters, its main symbol changes
with probability 50 % (chapter 3) or 25 % (chapter 4), otherwise one of its
parameters; a parameterless node always changes symbol. A new symbol has the
same arity (so the tree shape and depth stay unchanged); parameters both
symbols share are kept, obsolete ones dropped, new ones drawn from their
domains. A categorical parameter is redrawn among its other values; a
numeric one is, with equal chance, redrawn uniformly from its domain or
moved by Gaussian noise — σ = 10 % of the domain width (chapter 3) or
σ = max(0.1, |value| / 2) (chapter 4) — without clamping (thesis 4.2).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from common.gp._genome import Genome
from common.gp._primitives import ParamSpec, PrimitiveSet

__all__ = ["MutationVariant", "mutate_parameter", "node_mutation"]

MutationVariant = Literal["chapter3", "chapter4"]
_P_SYMBOL = {"chapter3": 0.5, "chapter4": 0.25}


def mutate_parameter(p: ParamSpec, value: float, rng: np.random.Generator,
                     variant: MutationVariant) -> float:
    """A new value for parameter ``p`` (matrix encoding) following the variant's rule."""
    if p.kind == "categorical":
        n = len(p.choices or ())
        if n < 2:
            return value
        return float((int(value) + 1 + int(rng.integers(n - 1))) % n)
    if rng.random() < 0.5:
        return p.draw(rng)
    sigma = 0.1 * p.width if variant == "chapter3" else max(0.1, abs(value) / 2.0)
    new = value + float(rng.normal(0.0, sigma))
    return float(round(new)) if p.kind == "integer" else new


def node_mutation(pset: PrimitiveSet, genome: Genome, rng: np.random.Generator,
                  variant: MutationVariant = "chapter4") -> Genome:
    """Mutate one node of ``genome``; returns a new genome (the input is untouched)."""
    sym = genome.sym.copy()
    par = genome.par.copy()
    i = int(rng.integers(len(sym)))
    s = int(sym[i])
    spec = pset.symbols[s]
    alternatives = pset.alternatives(s)
    change_symbol = not spec.params or rng.random() < _P_SYMBOL[variant]
    if change_symbol and alternatives:
        new = alternatives[int(rng.integers(len(alternatives)))]
        keep = set(pset.symbol_columns(new)) & set(pset.symbol_columns(s))
        row = pset.draw_params(rng, new)
        for c in keep:
            row[c] = par[i, c]
        sym[i] = new
        par[i] = row
    elif spec.params:
        j = int(rng.integers(len(spec.params)))
        c = pset.symbol_columns(s)[j]
        par[i, c] = mutate_parameter(spec.params[j], float(par[i, c]), rng, variant)
    return Genome(sym, par)
