"""Hypothesis strategies for random trees of every primitive set."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from common.gp import (
    Genome,
    PrimitiveSet,
    ant_primitives,
    node_mutation,
    osl_primitives,
    random_tree,
    regression_primitives,
)

PSETS: dict[str, PrimitiveSet] = {
    "ant": ant_primitives(),
    "osl": osl_primitives(),
    "osl_team_infotaxis": osl_primitives(team=True, infotaxis=True),
    "regression1": regression_primitives(1),
    "regression2": regression_primitives(2),
}


def tree_from(pset: PrimitiveSet, seed: int, depth: int, method: str, n_mut: int) -> Genome:
    """A random tree, then ``n_mut`` chapter-4 mutations (values may leave their domain)."""
    rng = np.random.default_rng(seed)
    g = random_tree(pset, rng, depth, "full" if method == "full" else "grow")
    for _ in range(n_mut):
        g = node_mutation(pset, g, rng, "chapter4")
    return g


@st.composite
def trees(draw: st.DrawFn, pset: PrimitiveSet, max_depth: int = 6) -> Genome:
    """One random tree of ``pset`` with depth limit 1..max_depth."""
    return tree_from(pset, draw(st.integers(0, 2**32 - 1)), draw(st.integers(1, max_depth)),
                     draw(st.sampled_from(["grow", "full"])), draw(st.integers(0, 3)))


@st.composite
def pset_and_pair(draw: st.DrawFn) -> tuple[PrimitiveSet, Genome, Genome]:
    """A primitive set and two random trees of it."""
    pset = PSETS[draw(st.sampled_from(sorted(PSETS)))]
    return pset, draw(trees(pset)), draw(trees(pset))


def deep_tree(pset: PrimitiveSet, rng: np.random.Generator, depth: int) -> Genome:
    """A tree of exactly ``depth``: a spine of functions (first child) with small side trees."""
    n_f = len(pset.functions)
    parts: list[Genome] = []

    def node(s: int) -> Genome:
        return Genome(np.array([s], dtype=np.int32), pset.draw_params(rng, s)[None, :])

    def build(level: int) -> None:
        if level == depth:
            parts.append(node(n_f + int(rng.integers(len(pset.terminals)))))
            return
        f = int(rng.integers(n_f))
        parts.append(node(f))
        build(level + 1)
        for _ in range(pset.symbols[f].arity - 1):
            side = min(2, depth - level - 1)
            parts.append(random_tree(pset, rng, side, "grow") if side >= 1
                         else node(n_f + int(rng.integers(len(pset.terminals)))))

    build(0)
    return Genome(np.concatenate([p.sym for p in parts]), np.concatenate([p.par for p in parts]))
