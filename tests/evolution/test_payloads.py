"""Tree payloads: the compact {sym, params} form, the older {sym, par} form, bad ones."""

from __future__ import annotations

import json

import numpy as np
import pytest

from common.config import load_experiment
from common.evolution import Method, genome_of_payload, method_of, payload_of_genome
from common.gp import GenomeError


@pytest.fixture(scope="module")
def engine() -> Method:
    return method_of(load_experiment("g1_stable_corner").model_copy(update={"population": 60}))


def _old_form(payload: dict, engine: Method) -> dict:
    """The matrix form's size, for comparison (reading real old payloads is tested on a
    database written by old code: tests/services/test_store_sqlite.py)."""
    genome = genome_of_payload(engine.pset, payload)
    cells = genome.par.astype(object)
    cells[np.isnan(genome.par)] = None
    return {"sym": genome.sym.tolist(), "par": cells.tolist()}


def test_round_trip_and_size(engine: Method) -> None:
    state = engine.init()
    genomes = engine.engine.ask(state)
    payloads = engine.ask(state)
    assert [genome_of_payload(engine.pset, p) for p in payloads] == genomes
    assert [payload_of_genome(g) for g in genomes] == payloads
    for p, g in zip(payloads, genomes, strict=True):
        assert set(p) == {"sym", "params"}
        assert len(p["params"]) == int(np.sum(~np.isnan(g.par)))
    compact = len(json.dumps(payloads))
    old = len(json.dumps([_old_form(p, engine) for p in payloads]))
    assert compact * 2 < old  # the matrix form spends most of its bytes on nulls


@pytest.mark.parametrize("change, message", [
    (lambda p: {"sym": [], "params": []}, "non-empty list of symbol ids"),
    (lambda p: {"sym": [99], "params": []}, "symbol ids in"),
    (lambda p: {**p, "params": [*p["params"], 1.0]}, "values, the symbols use"),
    (lambda p: {**p, "params": p["params"][:-1]}, "values, the symbols use"),
    (lambda p: {**p, "params": [float("inf")] * len(p["params"])}, "not finite"),
    (lambda p: {**p, "params": [float("nan")] * len(p["params"])}, "missing"),
])
def test_malformed_params_are_refused(engine: Method, change, message: str) -> None:
    payload = next(p for p in engine.ask(engine.init()) if p["params"])
    with pytest.raises(GenomeError, match=message):
        genome_of_payload(engine.pset, change(payload))
