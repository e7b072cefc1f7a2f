"""Readable output: numbered pseudo-code as in the thesis."""

from __future__ import annotations

from common.gp import Node, ant_primitives, genome_from_nodes, osl_primitives, render


def test_algorithm_4_4() -> None:
    pset = osl_primitives(infotaxis=True)
    tree = genome_from_nodes(pset, [Node("SO", {}), Node("wanderUpwind", {}),
                                    Node("Infotaxis", {})])
    assert render(pset, tree).splitlines() == [
        "1 if SO() then",
        "2   wanderUpwind()",
        "3 else",
        "4   Infotaxis()",
    ]


def test_algorithm_4_1_progn_reads_as_a_sequence() -> None:
    pset = osl_primitives(infotaxis=True)
    nodes = [Node("SO", {}), Node("Progn", {}), Node("moveUpwind", {"d": 0.5}),
             Node("Progn", {}), Node("moveUpwind", {"d": 0.237}),
             Node("moveRandom", {"d": 0.65}), Node("Infotaxis", {})]
    assert render(pset, genome_from_nodes(pset, nodes)) == "\n".join([
        "1 if SO() then",
        "2   moveUpwind(d = 0.5)",
        "3   moveUpwind(d = 0.237)",
        "4   moveRandom(d = 0.65)",
        "5 else",
        "6   Infotaxis()",
    ])


def test_parameters_nested_conditions_and_spiral_termination() -> None:
    pset = osl_primitives()
    nodes = [Node("HSO", {"t": 5.0}), Node("moveUpwind", {"d": -0.105}),
             Node("Progn", {}), Node("wanderUpwind", {}),
             Node("SO", {}),
             Node("spiral", {"dis_inc": 0.125, "iters": 4, "term": "PL", "t": 30.0}),
             Node("spiral", {"dis_inc": 0.0, "iters": 1, "term": "C", "t": 5.0})]
    assert render(pset, genome_from_nodes(pset, nodes)).splitlines() == [
        "1 if HSO(t = 5) then",
        "2   moveUpwind(d = -0.105)",
        "3 else",
        "4   wanderUpwind()",
        "5   if SO() then",
        "6     spiral(dis_inc = 0.125, iters = 4, term = PL(t = 30))",
        "7   else",
        "8     spiral(dis_inc = 0.0, iters = 1, term = C)",
    ]


def test_ant_program() -> None:
    pset = ant_primitives()
    g = genome_from_nodes(pset, [Node(n, {}) for n in ("IfFoodAhead", "move", "Progn",
                                                       "left", "move")])
    assert render(pset, g).splitlines() == [
        "1 if IfFoodAhead() then", "2   move()", "3 else", "4   left()", "5   move()"]
