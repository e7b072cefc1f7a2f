"""Standard GP subtree crossover (the SGP baseline, thesis 3.2.1.1).

The cut node in A is an inner node with probability 0.9 and a leaf with 0.1
(uniform within the class); the cut node in B uses the same bias but only
among subtrees that keep the offspring within the depth limit (17). The
offspring is A with the cut subtree replaced by B's.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from common.gp._genome import Genome
from common.gp._kernels import node_depths, subtree_ends, subtree_heights
from common.gp._primitives import PrimitiveSet

__all__ = ["subtree_crossover"]


def _biased_pick(rng: np.random.Generator, inner: npt.NDArray[np.intp],
                 leaves: npt.NDArray[np.intp], inner_bias: float) -> int:
    """Uniform pick in ``inner`` with probability ``inner_bias``, else in ``leaves``."""
    want_inner = rng.random() < inner_bias
    pool = inner if (want_inner and inner.size) or not leaves.size else leaves
    return int(pool[int(rng.integers(pool.size))])


def subtree_crossover(pset: PrimitiveSet, a: Genome, b: Genome, rng: np.random.Generator,
                      max_depth: int = 17, inner_bias: float = 0.9) -> Genome:
    """One offspring of A and B by depth-limited subtree crossover.

    Raises ValueError if A itself is deeper than ``max_depth`` (no cut in B
    could then respect the limit).
    """
    arity = pset.arity_array()
    a_inner = arity[a.sym] > 0
    cut = _biased_pick(rng, np.flatnonzero(a_inner), np.flatnonzero(~a_inner), inner_bias)
    cut_depth = int(node_depths(a.sym, arity)[cut])
    if cut_depth > max_depth:
        raise ValueError(f"parent A is deeper ({cut_depth}) than max_depth {max_depth}")
    fits = subtree_heights(b.sym, arity) + cut_depth <= max_depth
    b_inner = arity[b.sym] > 0
    donor = _biased_pick(rng, np.flatnonzero(fits & b_inner), np.flatnonzero(fits & ~b_inner),
                         inner_bias)
    a_end = int(subtree_ends(a.sym, arity)[cut])
    b_end = int(subtree_ends(b.sym, arity)[donor])
    sym = np.concatenate((a.sym[:cut], b.sym[donor:b_end], a.sym[a_end:]))
    par = np.concatenate((a.par[:cut], b.par[donor:b_end], a.par[a_end:]))
    return Genome(sym, par)
