"""Pinned numbers across versions: short runs must reproduce their fixtures exactly.

tests/fixtures/pinned_<name>.json holds what ``plumeforge evolve
tests/fixtures/<name>.yaml --local --json --processes 1`` printed when the
fixture was made: each generation's best/mean/median fitness, sizes and
diversity, and the hashes of the best genome and of the final population.
Rerun in-process here, the run must give the same numbers bit for bit.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from common.config import load_experiment
from common.evolution import LocalEvaluator, evolve, payload_sha256, population_sha256

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
NAMES = ("pinned_g1", "pinned_ei")
TABLE_KEYS = ("generation", "best_fitness", "mean_fitness", "median_fitness", "mean_size",
              "best_size", "evaluations", "diversity")

CHANGED = """{what} differs from tests/fixtures/{name}.json (made {produced_on} at commit
{commit} with numpy {numpy}, numba {numba}).
A changed RNG stream (seeds, draw order, SeedSequence use), changed kernel arithmetic
(simulator, episode kernel, fitness, Infotaxis) or a changed engine rule changes these
numbers. If that is a bug, fix it. If the change is deliberate, regenerate the fixture:
    .venv/bin/python tests/fixtures/regenerate_pinned.py {name}
and say in the commit which numbers changed and why (tests/fixtures/README.md)."""


def _fixture(name: str) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((FIXTURES / f"{name}.json").read_text())
    assert data["format"] == "plumeforge.pinned-run/1"
    return data


@pytest.mark.parametrize("name", NAMES)
def test_pinned_run_reproduces_its_fixture(name: str) -> None:
    pinned = _fixture(name)
    yaml_path = FIXTURES / f"{name}.yaml"
    assert yaml_path.read_text() == pinned["experiment_yaml"], (
        f"{yaml_path.name} was edited after {name}.json was made: regenerate the fixture")
    exp = load_experiment(str(yaml_path))
    with LocalEvaluator(exp, processes=1) as evaluator:
        result = evolve(exp, evaluator)
    got = [{k: s.to_dict()[k] for k in TABLE_KEYS} for s in result.history]
    info = {"name": name, "produced_on": pinned["produced_on"],
            "commit": pinned["versions"]["git_commit"][:12],
            "numpy": pinned["versions"]["numpy"], "numba": pinned["versions"]["numba"]}
    table = "\n".join(f"  generation {w['generation']}: best {w['best_fitness']!r} (now "
                      f"{g['best_fitness']!r}), mean {w['mean_fitness']!r} (now "
                      f"{g['mean_fitness']!r})" for w, g in zip(pinned["history"], got,
                                                                 strict=False))
    assert got == pinned["history"], CHANGED.format(what="the per-generation table",
                                                    **info) + "\n" + table
    assert result.best_fitness == pinned["best_fitness"]
    assert payload_sha256(result.best) == pinned["genome_sha256"], CHANGED.format(
        what="the best genome's hash", **info)
    assert population_sha256(result.engine, result.state) == pinned["population_sha256"], \
        CHANGED.format(what="the final population's hash", **info)


def test_the_fixtures_pin_a_run_that_moves() -> None:
    """The pinned table is not trivial: the best improves and individuals differ."""
    g1 = _fixture("pinned_g1")["history"]
    assert g1[-1]["best_fitness"] < g1[0]["best_fitness"]
    assert all(0.0 < row["best_fitness"] < 3.0 for row in g1)  # F2 ∈ [0, 3]
    assert len(g1) == 4 and all(row["diversity"] > 0.5 for row in g1)
    ei = _fixture("pinned_ei")
    assert len(ei["history"]) == 2 and ei["best"].startswith("Infotaxis(Df = ")
