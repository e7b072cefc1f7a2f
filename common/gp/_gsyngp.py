"""GSynGP crossover, distance and masks: the Python face of the numba kernel.

Variants (thesis 3.2.1.1): ``g1`` one step; ``gr`` a random number of steps
between 1 and half the distance, round(U(0,1)·D/2) but at least 1; ``gh``
half the distance, round(D/2) but at least 1 (rounding half up).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from common.gp._genome import Genome
from common.gp._gsyngp_kernel import gsyngp_kernel
from common.gp._lcs import align, distance_from_alignment
from common.gp._primitives import PrimitiveSet

__all__ = [
    "GSynGPResult",
    "GSynGPVariant",
    "gsyngp_crossover",
    "gsyngp_distance",
    "gsyngp_steps",
    "lcs_masks",
]

GSynGPVariant = Literal["g1", "gr", "gh"]
_MODE = {"g1": 0, "gr": 1, "gh": 2}
_SEED_BOUND = 2**31 - 1


@dataclass(frozen=True)
class GSynGPResult:
    """Offspring, the number of successful steps and the parents' distance D(A, B)."""

    child: Genome
    steps: int
    distance: int


def _run(pset: PrimitiveSet, a: Genome, b: Genome, rng: np.random.Generator, mode: int,
         max_steps: int, max_depth: int) -> GSynGPResult:
    seed = int(rng.integers(_SEED_BOUND))
    sym, par, steps, d0 = gsyngp_kernel(a.sym, a.par, b.sym, b.par, pset.arity_array(),
                                        pset.categorical_columns(), mode, max_steps, max_depth,
                                        seed)
    return GSynGPResult(Genome(sym, par), int(steps), int(d0))


def gsyngp_crossover(pset: PrimitiveSet, a: Genome, b: Genome, rng: np.random.Generator,
                     variant: GSynGPVariant = "g1", max_depth: int = 17) -> GSynGPResult:
    """Offspring of A moved towards B by the G1, GR or GH iteration rule.

    Every intermediate offspring stays within ``max_depth``.
    """
    return _run(pset, a, b, rng, _MODE[variant], 0, max_depth)


def gsyngp_steps(pset: PrimitiveSet, a: Genome, b: Genome, rng: np.random.Generator,
                 k: int, max_depth: int = 17) -> GSynGPResult:
    """Offspring after (up to) exactly ``k`` steps from A towards B."""
    return _run(pset, a, b, rng, 3, k, max_depth)


def gsyngp_distance(pset: PrimitiveSet, a: Genome, b: Genome) -> int:
    """D(A, B) of Equation 3.1: operations needed to turn A into B."""
    col_a, col_b, common = align(a.sym, b.sym)
    return int(distance_from_alignment(a.sym, b.sym, pset.arity_array(), col_a, col_b, common))


def lcs_masks(pset: PrimitiveSet, a: Genome, b: Genome) -> tuple[list[str], list[str]]:
    """The masks M_A, M_B in the thesis's notation.

    LCS symbols appear bare, non-common symbols with an ``F_``/``T_`` prefix,
    blanks as ``""``.
    """
    col_a, col_b, common = align(a.sym, b.sym)
    m_a: list[str] = []
    m_b: list[str] = []
    for ia, ib, c in zip(col_a, col_b, common, strict=True):
        for idx, g, mask in ((ia, a, m_a), (ib, b, m_b)):
            if idx < 0:
                mask.append("")
                continue
            sym = pset.symbols[int(g.sym[idx])]
            mask.append(sym.name if c else ("F_" if sym.arity else "T_") + sym.name)
    return m_a, m_b
