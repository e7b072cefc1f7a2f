"""The three primitive sets of the thesis, as data (thesis 3.2.1.2, 4.2, 5.2).

docs/gp.md, "Genome and primitive sets", describes them.

All functions are binary. The thesis's symbolic-regression ``sin``, ``cos``,
``exp`` and ``lnmod`` act on "the left subtree" (3.2.1.2), i.e. they are
binary nodes whose right subtree is never evaluated; keeping every function
binary is what lets GSynGP's four operations preserve the function/terminal
balance of a prefix string. The factories are cached: a set is immutable and
caches its lookup arrays.
"""

from __future__ import annotations

from functools import cache

from common.gp._primitives import ParamSpec, PrimitiveSet, Symbol

__all__ = ["ant_primitives", "osl_primitives", "regression_primitives"]

_STEP = (0.25, 0.5, 1.0)  # d ∈ {0.25, 0.5, 1.0} m
_TEAMMATE = ParamSpec("nt", "categorical", ("all", "so", "nso"))
_RANGE = ParamSpec("r", "real", low=1.5, high=40.0)  # r ∈ [1.5, 40] m


@cache
def osl_primitives(team: bool = False, infotaxis: bool = False) -> PrimitiveSet:
    """The odour-source-localisation set (thesis 4.2), optionally with team and Infotaxis.

    ``team`` adds Neighbours(nt, r), moveTowards(nt, d, r) and
    moveAway(nt, d, r) (thesis 5.2); ``infotaxis`` adds the ``Infotaxis()``
    terminal of GPInfotaxis (thesis 4.4).
    """
    d = ParamSpec("d", "real", _STEP)
    functions = [
        Symbol("SO", 2, style="if"),
        Symbol("HSO", 2, (ParamSpec("t", "real", low=1.0, high=500.0),), style="if"),
        Symbol("Progn", 2, style="seq"),
    ]
    terminals = [
        Symbol("wanderUpwind", 0),
        Symbol("wanderCrosswind", 0),
        Symbol("wanderDownwind", 0),
        Symbol("moveRandom", 0, (d,)),
        Symbol("moveUpwind", 0, (d,)),
        Symbol("spiral", 0, (
            ParamSpec("dis_inc", "real", (0.0, 0.125, 0.25, 0.5, 0.75)),
            ParamSpec("iters", "integer", (1, 2, 3)),
            ParamSpec("term", "categorical", ("C", "SO", "PL", "HSO")),
            ParamSpec("t", "real", (5.0, 10.0, 20.0, 30.0)),
        )),
    ]
    name = "osl"
    if team:
        name += "_team"
        functions.append(Symbol("Neighbours", 2, (_TEAMMATE, _RANGE), style="if"))
        terminals.append(Symbol("moveTowards", 0, (_TEAMMATE, d, _RANGE)))
        terminals.append(Symbol("moveAway", 0, (_TEAMMATE, d, _RANGE)))
    if infotaxis:
        name += "_infotaxis"
        terminals.append(Symbol("Infotaxis", 0))
    return PrimitiveSet(name, tuple(functions), tuple(terminals))


@cache
def regression_primitives(n_vars: int = 1) -> PrimitiveSet:
    """Symbolic regression (thesis 3.2.1.2): + − × %, sin cos exp lnmod, x_i, const U[−1, 1]."""
    if n_vars not in (1, 2):
        raise ValueError(f"n_vars must be 1 or 2, got {n_vars}")
    binary = [Symbol(n, 2) for n in ("add", "sub", "mul", "div")]
    unary = [Symbol(n, 2, ignored_children=(1,)) for n in ("sin", "cos", "exp", "lnmod")]
    variables = [Symbol(v, 0) for v in ("x", "y")[:n_vars]]
    const = Symbol("const", 0, (ParamSpec("value", "real", low=-1.0, high=1.0),))
    return PrimitiveSet(f"regression{n_vars}", tuple(binary + unary), (*variables, const))


@cache
def ant_primitives() -> PrimitiveSet:
    """Artificial ant (Koza 1992; thesis 3.2.1.2): IfFoodAhead, Progn; left, right, move."""
    return PrimitiveSet(
        "ant",
        (Symbol("IfFoodAhead", 2, style="if"), Symbol("Progn", 2, style="seq")),
        (Symbol("left", 0), Symbol("right", 0), Symbol("move", 0)),
    )
