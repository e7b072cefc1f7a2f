"""Genome representation: parse/validate, JSON round trip, size, depth, initialisation."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.gp import (
    Genome,
    GenomeError,
    Node,
    ant_primitives,
    depth,
    genome_from_json,
    genome_from_nodes,
    genome_nodes,
    genome_to_json,
    osl_primitives,
    ramped_half_and_half,
    validate,
)
from tests.gp.gp_strategies import PSETS, trees


@settings(max_examples=60, deadline=None)
@given(data=st.data(), name=st.sampled_from(sorted(PSETS)))
def test_json_round_trip_is_exact(data: st.DataObject, name: str) -> None:
    pset = PSETS[name]
    g = data.draw(trees(pset))
    text = json.dumps(genome_to_json(pset, g), allow_nan=False)
    back = genome_from_json(pset, json.loads(text))
    assert back == g
    assert len(back) == len(g) and depth(pset, back) == depth(pset, g)


def test_size_and_depth_of_a_hand_built_tree() -> None:
    pset = ant_primitives()
    nodes = [Node(n, {}) for n in ("IfFoodAhead", "move", "Progn", "left", "Progn",
                                   "right", "move")]
    g = genome_from_nodes(pset, nodes)
    assert len(g) == 7 and g.size == 7
    assert depth(pset, g) == 3
    assert [n.symbol for n in genome_nodes(pset, g)] == [n.symbol for n in nodes]


def test_parameters_keep_types_and_names() -> None:
    pset = osl_primitives()
    nodes = [Node("HSO", {"t": 240.0}), Node("moveUpwind", {"d": 0.5}),
             Node("spiral", {"dis_inc": 0.125, "iters": 4, "term": "PL", "t": 30.0})]
    g = genome_from_nodes(pset, nodes)
    assert genome_nodes(pset, g) == nodes
    assert genome_to_json(pset, g)["nodes"][2]["params"] == {
        "dis_inc": 0.125, "iters": 4, "term": "PL", "t": 30.0}


@pytest.mark.parametrize(("nodes", "message"), [
    ([Node("Progn", {}), Node("move", {})], "missing or spare"),
    ([Node("move", {}), Node("move", {})], "missing or spare"),
    ([Node("jump", {})], "unknown symbol 'jump'"),
])
def test_invalid_ant_trees_are_rejected_with_a_reason(nodes: list[Node], message: str) -> None:
    with pytest.raises(GenomeError, match=message):
        genome_from_nodes(ant_primitives(), nodes)


@pytest.mark.parametrize(("node", "message"), [
    (Node("moveUpwind", {}), r"\['d'\] required"),
    (Node("moveUpwind", {"d": "far"}), "expected a number"),
    (Node("spiral", {"dis_inc": 0.0, "iters": 1.5, "term": "C", "t": 5.0}),
     "expected an integer"),
    (Node("spiral", {"dis_inc": 0.0, "iters": 1, "term": "XX", "t": 5.0}),
     r"'XX' not in \['C', 'SO', 'PL', 'HSO'\]"),
    (Node("moveUpwind", {"d": float("inf")}), "not finite"),
])
def test_bad_parameters_name_node_field_and_allowed_values(node: Node, message: str) -> None:
    nodes = [Node("SO", {}), node, Node("wanderUpwind", {})]
    with pytest.raises(GenomeError, match=message):
        genome_from_nodes(osl_primitives(), nodes)


def test_out_of_domain_numbers_are_valid() -> None:
    # mutation does not clamp (thesis 4.2): moveUpwind(d = -0.105) is a legal gene
    g = genome_from_nodes(osl_primitives(), [Node("SO", {}), Node("moveUpwind", {"d": -0.105}),
                                             Node("wanderUpwind", {})])
    validate(osl_primitives(), g)


def test_validate_rejects_filled_unused_parameter_cells() -> None:
    pset = osl_primitives()
    g = genome_from_nodes(pset, [Node("SO", {}), Node("wanderUpwind", {}),
                                 Node("wanderDownwind", {})])
    par = g.par.copy()
    par[1, pset.column("d")] = 0.5
    with pytest.raises(GenomeError, match=r"node 1 .*'d' unexpected"):
        validate(pset, Genome(g.sym, par))


@pytest.mark.parametrize("name", sorted(PSETS))
def test_ramped_half_and_half_spans_depths_2_to_6(name: str) -> None:
    pset = PSETS[name]
    pop = ramped_half_and_half(pset, np.random.default_rng(0), 100)
    depths = np.array([depth(pset, g) for g in pop])
    assert depths.min() >= 1 and depths.max() == 6
    limit = 2 + np.arange(100) % 5
    assert np.all(depths <= limit)
    full = (np.arange(100) // 5) % 2 == 0
    assert np.array_equal(depths[full], limit[full])  # full trees reach their limit exactly
    for g in pop:
        validate(pset, g)
