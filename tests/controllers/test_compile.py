"""Compiling genomes for the episode kernel, and the start of an episode (numbers)."""

from __future__ import annotations

import numpy as np
import pytest

from common.config import load_environment
from common.controllers._compile import OPCODES, ControllerCompileError, compile_controller
from common.gp import Genome, Node, PrimitiveSet, genome_from_nodes, osl_primitives
from common.gp._init import ramped_half_and_half
from common.gp._primitives import Symbol
from common.infotaxis import PlumeModel
from common.sim import derive_seed, episode_start, make_world, start_poses

_MODEL = PlumeModel(df_m2ps=1.0, rate_hz=1.0, tau_s=100.0)
_CODE = {name: (op, params) for op, (name, params) in OPCODES.items()}


def _reference(pset: PrimitiveSet, genome: Genome) -> tuple[list[int], np.ndarray, list[int],
                                                            list[int]]:
    """op, par, second, cont by walking the tree recursively (the module docstring's
    definitions, written independently of the compiler)."""
    n = len(genome)
    op = [_CODE[pset.symbols[int(s)].name][0] for s in genome.sym]
    par = np.full((n, 4), np.nan)
    for i, s in enumerate(genome.sym):
        for k, name in enumerate(_CODE[pset.symbols[int(s)].name][1]):
            par[i, k] = genome.par[i, pset.column(name)]
    second, cont = [-1] * n, [-1] * n

    def end(i: int) -> int:  # one past the subtree of node i
        at = i + 1
        for _ in range(pset.symbols[int(genome.sym[i])].arity):
            at = end(at)
        return at

    def walk(i: int, after: int) -> int:  # `after`: the node run when i's subtree is done
        cont[i] = after
        if pset.symbols[int(genome.sym[i])].arity == 0:
            return i + 1
        second[i] = snd = end(i + 1)
        walk(i + 1, snd if op[i] == 2 else after)  # Progn runs its second child next
        return walk(snd, after)

    assert walk(0, -1) == n
    return op, par, second, cont


@pytest.mark.parametrize("team,infotaxis", [(False, False), (True, False), (True, True)])
def test_compiled_arrays_match_a_recursive_reading_of_the_tree(team: bool,
                                                               infotaxis: bool) -> None:
    pset = osl_primitives(team=team, infotaxis=infotaxis)
    model = _MODEL if infotaxis else None
    genomes = ramped_half_and_half(pset, np.random.default_rng(3), 60, 2, 7)
    assert max(len(g) for g in genomes) > 40  # deep trees are in the sample
    for g in genomes:
        ctl = compile_controller(pset, g, model)
        op, par, second, cont = _reference(pset, g)
        assert ctl.op.tolist() == op
        np.testing.assert_array_equal(ctl.par, par)
        assert ctl.second.tolist() == second
        assert ctl.cont.tolist() == cont
        assert (ctl.infotaxis.size > 0) == (infotaxis and 18 in op)


def test_compile_errors_name_the_first_node_at_fault() -> None:
    plain = osl_primitives()
    foreign = PrimitiveSet("osl+foo", plain.functions, (*plain.terminals, Symbol("foo", 0)))
    g = genome_from_nodes(foreign, [Node("Progn", {}), Node("moveUpwind", {"d": 2.0}),
                                    Node("foo", {})])
    with pytest.raises(ControllerCompileError, match=r"node 3: symbol 'foo' is not an "
                                                     r"odour-search primitive"):
        compile_controller(foreign, g)
    with_infotaxis = osl_primitives(infotaxis=True)
    tree = genome_from_nodes(with_infotaxis, [Node("Progn", {}), Node("moveUpwind", {"d": 1.0}),
                                              Node("Infotaxis", {})])
    with pytest.raises(ControllerCompileError, match=r"node 3: Infotaxis\(\) needs"):
        compile_controller(with_infotaxis, tree)
    ok = compile_controller(with_infotaxis, tree, _MODEL)
    assert ok.op.tolist() == [2, 14, 18] and ok.infotaxis.size > 0


@pytest.mark.parametrize("parts,robots,pinned", [((0, 0, 0, 0), 1, 1484405855),
                                                 ((7, 12, 499, 2), 3, 818699363),
                                                 ((0x5EED_7A11, 29), 5, 47324189)])
def test_episode_start_gives_the_poses_and_seed_of_two_separate_draws(
        parts: tuple[int, ...], robots: int, pinned: int) -> None:
    """The kernel seed is the first 32-bit word of SeedSequence(parts)'s state, shifted
    right by one (31 bits for numba's generator), written out here rather than through
    kernel_seed; `pinned` is its value (numpy 2.x), so a changed formula or SeedSequence
    — which changes every episode's motion noise — fails here."""
    config = load_environment("meandering")
    poses, seed = episode_start(config, "corner", parts[-1], robots, parts, make_world(config))
    expected = start_poses(config, "corner", parts[-1], robots, np.random.default_rng(list(parts)))
    np.testing.assert_array_equal(poses, expected)
    word = np.random.SeedSequence(list(parts)).generate_state(1, dtype=np.uint32)[0]
    assert seed == int(word) >> 1 == pinned
    assert derive_seed(*parts) == pinned  # the evaluation seeds use the same formula
    assert 0 <= seed < 2**31
