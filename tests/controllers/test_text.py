"""Controller text: bundled files, render ↔ parse round trip, hand-edit errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings

from common.controllers import (
    ControllerSyntaxError,
    controller_names,
    controllers_dir,
    load_controller,
    load_named_controller,
    parse_controller,
    write_controller,
)
from common.gp import (
    Genome,
    Node,
    PrimitiveSet,
    genome_from_nodes,
    genome_nodes,
    osl_primitives,
    ramped_half_and_half,
    render,
    validate,
)
from tests.gp.gp_strategies import trees

OSL = osl_primitives()
TEAM = osl_primitives(team=True)
GPI = osl_primitives(infotaxis=True)
ALL = osl_primitives(team=True, infotaxis=True)
TEAM_SYMBOLS = {"Neighbours", "moveTowards", "moveAway"}


def _body(name: str) -> str:
    text = (controllers_dir() / f"{name}.txt").read_text(encoding="utf-8")
    return "\n".join(ln for ln in text.splitlines() if not ln.startswith("#"))


def _reparsed(pset: PrimitiveSet, g: Genome) -> Genome:
    return parse_controller(render(pset, g), pset)


# --- bundled controllers -------------------------------------------------------------


def test_the_thesis_controllers_are_bundled() -> None:
    names = set(controller_names())
    required = {"alg_4_4", "alg_4_5", *(f"alg_6_{k}" for k in range(1, 7)), "random_walk"}
    assert required <= names


@pytest.mark.parametrize("name", controller_names())
def test_bundled_file_parses_validates_and_is_canonical(name: str) -> None:
    pset, g = load_named_controller(name)
    validate(pset, g)
    assert render(pset, g) == _body(name)  # files are stored exactly as render prints them
    used = {n.symbol for n in genome_nodes(pset, g)}
    assert ("team" in pset.name) == (bool(used & TEAM_SYMBOLS) or name == "alg_6_4")
    assert ("infotaxis" in pset.name) == ("Infotaxis" in used)


def test_algorithm_4_4_is_the_four_line_controller() -> None:
    pset, g = load_named_controller("alg_4_4")
    assert pset is GPI
    assert g == genome_from_nodes(GPI, [Node("SO", {}), Node("wanderUpwind", {}),
                                        Node("Infotaxis", {})])
    assert render(pset, g).splitlines() == [
        "1 if SO() then", "2   wanderUpwind()", "3 else", "4   Infotaxis()"]


def test_evolved_out_of_domain_values_are_kept() -> None:
    _, g42 = load_named_controller("alg_4_2")
    nodes = genome_nodes(GPI, g42)
    assert [n.params["d"] for n in nodes if n.symbol == "moveUpwind"][:2] == [0.234, -0.105]
    spirals = [n.params for n in nodes if n.symbol == "spiral"]
    assert spirals == [{"dis_inc": 0.125, "iters": 4, "term": "PL", "t": 30.0},
                       {"dis_inc": 0.102, "iters": 3, "term": "HSO", "t": 30.0}]
    _, g66 = load_named_controller("alg_6_6")
    nodes = genome_nodes(TEAM, g66)
    assert nodes[0] == Node("HSO", {"t": 221.4})
    assert nodes[3].params == {"dis_inc": 0.75, "iters": 4, "term": "SO", "t": 5.0}
    assert [n.params for n in nodes if n.symbol == "Neighbours"] == [{"nt": "nso", "r": 5.0}]
    assert nodes[-1] == Node("moveTowards", {"nt": "all", "d": 2.975, "r": 40.0})


def test_random_walk_is_one_undirected_step() -> None:
    pset, g = load_named_controller("random_walk")
    assert genome_nodes(pset, g) == [Node("moveRandom", {"d": 0.5})]


# --- round trip ------------------------------------------------------------------------


@pytest.mark.parametrize("pset", [OSL, TEAM, ALL], ids=lambda p: p.name)
def test_render_parse_round_trip_on_initial_populations(pset: PrimitiveSet) -> None:
    progn = pset.index("Progn")
    for g in ramped_half_and_half(pset, np.random.default_rng(7), 150):
        g1 = _reparsed(pset, g)
        assert _reparsed(pset, g1) == g1
        assert render(pset, g1) == render(pset, _reparsed(pset, g1))
        # the same nodes in the same order; only Progn's grouping may change
        assert list(g.sym[g.sym != progn]) == list(g1.sym[g1.sym != progn])


@settings(max_examples=80, deadline=None)
@given(g=trees(TEAM))
def test_round_trip_on_mutated_team_trees(g: Genome) -> None:
    g1 = _reparsed(TEAM, g)
    assert _reparsed(TEAM, g1) == g1
    progn = TEAM.index("Progn")
    assert list(g.sym[g.sym != progn]) == list(g1.sym[g1.sym != progn])
    # numbers survive to render's 3 decimals; C / SO() spirals get the first t
    keep = g.sym != progn
    a, b = g.par[keep], g1.par[g1.sym != progn]
    t_col = TEAM.column("t")
    spiral_no_t = (g.sym[keep] == TEAM.index("spiral")) & (a[:, TEAM.column("term")] <= 1)
    a[spiral_no_t, t_col] = 5.0
    assert np.allclose(a, b, atol=5e-4, rtol=1e-9, equal_nan=True)


@settings(max_examples=60, deadline=None)
@given(g=trees(OSL))
def test_round_trip_on_mutated_osl_trees(g: Genome) -> None:
    g1 = _reparsed(OSL, g)
    assert _reparsed(OSL, g1) == g1


def test_statements_in_sequence_are_a_right_nested_progn() -> None:
    g = parse_controller("wanderUpwind()\nwanderCrosswind()\nwanderDownwind()", OSL)
    assert [n.symbol for n in genome_nodes(OSL, g)] == [
        "Progn", "wanderUpwind", "Progn", "wanderCrosswind", "wanderDownwind"]


def test_trailing_statements_after_if_else_join_a_sequence() -> None:
    g = parse_controller("if SO() then\n  wanderUpwind()\nelse\n  wanderDownwind()\n"
                         "moveRandom(d = 1)", OSL)
    assert [n.symbol for n in genome_nodes(OSL, g)] == [
        "Progn", "SO", "wanderUpwind", "wanderDownwind", "moveRandom"]


def test_numbers_comments_blank_lines_and_indent_width_do_not_matter() -> None:
    rendered = _body("alg_6_1")
    loose = "\n".join(
        "    " * ((len(ln.split(" ", 1)[1]) - len(ln.split(" ", 1)[1].lstrip())) // 2)
        + ln.split(" ", 1)[1].lstrip() + "   # edited\n"
        for ln in rendered.splitlines())
    assert parse_controller("# header\n\n" + loose, OSL) == parse_controller(rendered, OSL)


def test_parameters_by_name_in_any_order() -> None:
    g = parse_controller("spiral(term = PL(t = 20), iters = 2, dis_inc = 0.25)", OSL)
    assert genome_nodes(OSL, g) == [
        Node("spiral", {"dis_inc": 0.25, "iters": 2, "term": "PL", "t": 20.0})]
    g = parse_controller("moveAway(r = 3, d = 1, nt = so)", TEAM)
    assert g.par[0, TEAM.column("nt")] == 1.0  # index of "so" in (all, so, nso)


@pytest.mark.parametrize(("term", "expected"), [
    ("C", ("C", 5.0)), ("SO()", ("SO", 5.0)), ("SO", ("SO", 5.0)),
    ("PL(t = 30)", ("PL", 30.0)), ("HSO(t = 5)", ("HSO", 5.0)), ("PL(t = 7.5)", ("PL", 7.5)),
])
def test_spiral_termination_syntax(term: str, expected: tuple[str, float]) -> None:
    g = parse_controller(f"spiral(dis_inc = 0, iters = 1, term = {term})", OSL)
    params = genome_nodes(OSL, g)[0].params
    assert (params["term"], params["t"]) == expected


# --- hand-edit errors ------------------------------------------------------------------

_BASE = ["if SO() then", "  moveUpwind(d = 0.5)", "else", "  wanderCrosswind()"]


def _edit(line: int, new: str | None) -> str:
    lines = list(_BASE)
    if new is None:
        del lines[line - 1]
    else:
        lines[line - 1] = new
    return "\n".join(f"{k} {ln}" for k, ln in enumerate(lines, 1))


@pytest.mark.parametrize(("text", "line", "needles"), [
    (_edit(2, "  moveUpWind(d = 0.5)"), 2,
     ["unknown primitive 'moveUpWind'", "did you mean moveUpwind", "wanderCrosswind"]),
    (_edit(4, "  moveAway(nt = sensing, d = 0.5, r = 2)"), 4, []),  # osl has no moveAway
    (_edit(2, "  moveUpwind()"), 2, ["missing d", "a finite number"]),
    (_edit(2, "  moveUpwind(d = fast)"), 2, ["d = fast is not a number", "0.25, 0.5, 1"]),
    (_edit(2, "  moveUpwind(d = 0.5, speed = 2)"), 2, ["no parameter 'speed'", "moveUpwind(d)"]),
    (_edit(2, "  moveUpwind(d = 0.5, d = 1)"), 2, ["'d' of moveUpwind is given twice"]),
    (_edit(3, None) + "\n", 1, ["'if' on line 1 has no 'else'", "both branches"]),
    (_edit(4, "wanderCrosswind()"), 4, ["expected an indented block after 'else' on line 3"]),
    (_edit(4, " wanderCrosswind()") + "\n5   wanderUpwind()", 5, ["unexpected indentation"]),
    (_edit(3, "  else"), 3, ["'else' without a matching 'if ... then'", "line 1"]),
    (_edit(4, "  wanderCrosswind()") + "\n5  wanderUpwind()", 5,
     ["unexpected indentation: 1 space where the block is at 0"]),
    (_edit(1, "if wanderUpwind() then"), 1, ["not a condition", "SO, HSO"]),
    (_edit(1, "if SO()"), 1, ["expected 'then'"]),
    (_edit(2, "  SO()"), 2, ["SO is a condition", "if SO(...) then"]),
    (_edit(2, "  spiral(dis_inc = 0.5, iters = 1.5, term = C)"), 2, ["not a whole number"]),
    (_edit(2, "  spiral(dis_inc = 0.5, iters = 1, term = PL)"), 2, ["needs a time threshold"]),
    (_edit(2, "  spiral(dis_inc = 0.5, iters = 1, term = stop)"), 2,
     ["term = stop is not allowed", "PL(t = ...)"]),
    (_edit(2, "  moveUpwind(d = 1e999)"), 2, ["not finite"]),
    (_edit(2, "  moveUpwind(d: 0.5)"), 2, ["unexpected character ':'"]),
    (_edit(2, "  Progn()"), 2, ["Progn is not written out"]),
    ("# nothing here\n", 1, ["no statements"]),
])
def test_hand_edit_errors_name_the_line_and_problem(text: str, line: int,
                                                    needles: list[str]) -> None:
    with pytest.raises(ControllerSyntaxError) as err:
        parse_controller(text, OSL, source="edited.txt")
    message = str(err.value)
    assert message.startswith(f"edited.txt:{line}: ")
    assert err.value.line == line
    for needle in needles:
        assert needle in message


def test_bad_categorical_value_lists_the_choices() -> None:
    text = "if Neighbours(nt = sensing, r = 5) then\n  wanderUpwind()\nelse\n  wanderUpwind()"
    with pytest.raises(ControllerSyntaxError, match=r"^x:1: .*nt = sensing is not allowed; "
                                                    r"nt is one of all, so, nso"):
        parse_controller(text, TEAM, source="x")


def test_indentation_matching_no_open_block() -> None:
    text = "if SO() then\n    wanderUpwind()\n  wanderUpwind()\nelse\n  wanderUpwind()"
    with pytest.raises(ControllerSyntaxError, match=r"^s:3: this line is indented 2 spaces, "
                                                    r"matching neither the block above \(4\)"):
        parse_controller(text, OSL, source="s")


# --- files -----------------------------------------------------------------------------


def test_write_then_load_keeps_genome_and_set(tmp_path: Path) -> None:
    pset, g = load_named_controller("alg_6_5")
    path = tmp_path / "mine.txt"
    write_controller(path, pset, g, header="G*_{3,b}, tweaked by hand\n# second line")
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[:3] == ["# G*_{3,b}, tweaked by hand", "# second line",
                         "# primitives: osl_team"]
    assert load_named_controller(path) == (pset, g)
    assert load_controller(path, pset) == g


def test_load_errors_name_the_file(tmp_path: Path) -> None:
    path = tmp_path / "broken.txt"
    path.write_text("# primitives: osl\nmoveUpwind(d = 0.5)\n  wanderUpwind()\n")
    with pytest.raises(ControllerSyntaxError, match=rf"^{path}:3: unexpected indentation"):
        load_named_controller(path)
    path.write_text("# primitives: osl_swarm\nwanderUpwind()\n")
    with pytest.raises(ControllerSyntaxError, match=r":1: unknown primitive set 'osl_swarm'"):
        load_named_controller(path)


def test_named_controllers_by_stem_or_file_name() -> None:
    assert load_named_controller("alg_6_2") == load_named_controller("alg_6_2.txt")
    with pytest.raises(FileNotFoundError, match="bundled: alg_4_1"):
        load_named_controller("alg_9_9")


def test_errors_in_a_file_with_a_header_give_file_line_and_listing_number() -> None:
    text = "# primitives: osl\n# a header line\n" + _edit(2, "  moveUpwind(d = x)")
    with pytest.raises(ControllerSyntaxError, match=r"^f:4: \(numbered 2\) moveUpwind: d = x "):
        parse_controller(text, OSL, source="f")
    with pytest.raises(ControllerSyntaxError, match=r"^f:4: \(numbered 2\) unexpected char"):
        parse_controller(text.replace("d = x", "d = 0.5;"), OSL, source="f")
