"""The coordinator's per-generation work, made cheaper, gives the same numbers.

The statistics, the best individual and the engine-state blob are computed
from the state instead of from payloads (less CPU taken from the workers);
each is compared here with the straightforward payload-based reference.
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np
import pytest

from common.config import load_experiment
from common.evolution import Method, generation_stats, method_of
from common.gp import Genome, state_from_bytes, state_to_json


def _states(name: str, tells: int = 3) -> tuple[Method, list[Any]]:
    """States after each of `tells` tells with random fitness (NaN and ties included)."""
    exp = load_experiment(name).model_copy(update={"population": 60})
    engine = method_of(exp)
    rng = np.random.default_rng(11)
    state, states = engine.init(), []
    for _ in range(tells):
        n = len(engine.ask(state))
        fitness = rng.choice([0.25, 0.5, 1.0, 2.0, np.nan, np.inf], size=n)
        fitness[: n // 2] = rng.random(n // 2)
        state = engine.tell(state, fitness)
        states.append(state)
    return engine, states


def _reference_stats(engine: Method, state: Any) -> tuple[Any, ...]:
    """generation_stats as it was computed from payloads."""
    payloads, f = engine.population(state)
    sizes = np.array([engine.size(p) for p in payloads])
    best = int(np.argmin(f))
    distinct = len({repr(p) for p in payloads}) / len(payloads)
    return (float(f[best]), float(np.mean(f)), float(np.median(f)), float(sizes.mean()),
            int(sizes[best]), distinct)


@pytest.mark.parametrize("name", ["g1_stable_corner", "ei_short"])
def test_generation_stats_equal_the_payload_reference(name: str) -> None:
    engine, states = _states(name)
    for state in states:
        s = generation_stats(engine, state, 3, 60, 1.5)
        got = (s.best_fitness, s.mean_fitness, s.median_fitness, s.mean_size, s.best_size,
               s.diversity)
        assert got == _reference_stats(engine, state)
        payloads, f = engine.population(state)
        best, best_fitness = engine.best(state)
        assert best == payloads[int(np.argmin(f))] and best_fitness == float(np.min(f))


def test_duplicates_count_once_and_signed_zeros_twice() -> None:
    engine, states = _states("g1_stable_corner", tells=1)
    state = states[0]
    g = state.population[0]
    copy = Genome(g.sym.copy(), g.par.copy())
    nan_bits = g.par.copy()
    nan_bits[np.isnan(nan_bits)] = np.frombuffer(b"\x01\x00\x00\x00\x00\x00\xf8\x7f", "<f8")[0]
    signed = g.par.copy()
    signed[~np.isnan(signed)] = 0.0
    negated = signed.copy()
    negated[~np.isnan(negated)] = -0.0
    population = (g, copy, Genome(g.sym, nan_bits), Genome(g.sym, signed),
                  Genome(g.sym, negated))
    crafted = type(state)(**{**state.__dict__, "population": population,
                             "fitness": np.arange(5.0)})
    payloads, _ = engine.population(crafted)
    assert len({repr(p) for p in payloads}) == 3  # g = copy = other NaN bits; 0.0; -0.0
    assert len(set(engine.genotype_keys(crafted))) == 3
    assert generation_stats(engine, crafted, 0, 5, 0.0).diversity == 3 / 5


def _same_state(a: Any, b: Any, engine: Method) -> None:
    assert state_to_json(engine.pset, a) == state_to_json(engine.pset, b)
    np.testing.assert_array_equal(a.fitness, b.fitness)
    assert all(np.array_equal(x.par, y.par, equal_nan=True)
               for x, y in zip(a.population + a.pending, b.population + b.pending, strict=True))


def test_engine_state_blob_reads_back_exactly() -> None:
    """Format-2 blobs; format-1 blobs written by old code are read in
    tests/services/test_store_sqlite.py, from tests/fixtures/legacy/."""
    engine, states = _states("g1_stable_corner")
    state = states[-1]
    assert np.isnan(state.fitness).any() or np.isinf(state.fitness).any()
    blob = engine.dumps(state)
    assert blob[:4] == b"PK\x03\x04"  # format 2: an .npz archive
    for restored in (engine.loads(blob), state_from_bytes(engine.pset, blob)):
        _same_state(restored, state, engine)
    assert engine.dumps(engine.loads(blob)) == blob  # the encoding is a function of the state
    # and the run continues identically from the restored state
    fitness = np.linspace(0.0, 1.0, len(engine.ask(state)))
    after = engine.tell(engine.loads(blob), fitness)
    assert engine.ask(after) == engine.ask(engine.tell(state, fitness))


def test_a_state_with_nothing_pending_round_trips() -> None:
    engine, states = _states("g1_stable_corner", tells=1)
    empty = type(states[0])(**{**states[0].__dict__, "pending": ()})
    _same_state(engine.loads(engine.dumps(empty)), empty, engine)


def _rewrite(blob: bytes, **changes: np.ndarray) -> bytes:
    with np.load(io.BytesIO(blob)) as arrays:
        content = {k: arrays[k] for k in arrays.files}
    content.update(changes)
    for key in [k for k, v in changes.items() if v.size == 0 and v.dtype == np.bool_]:
        del content[key]  # an empty bool array means: drop that member
    out = io.BytesIO()
    np.savez(out, **content)
    return out.getvalue()


@pytest.mark.parametrize(("change", "message"), [
    ({"population_sizes": np.array([1, 2, 3], np.int32)}, "genome sizes add up to 6"),
    ({"pending_sym": np.array([99], np.uint8)}, "pending: genome sizes add up to"),
    ({"fitness": np.zeros(3)}, "3 fitness values for 60 genomes"),
    ({"population_par": np.zeros(2)}, "population: 2 parameter values, the symbols use"),
    ({"pending_sizes": np.zeros(0, np.bool_)}, "lacks 'pending_sizes"),
])
def test_a_damaged_blob_is_refused_saying_what_is_wrong(change: dict[str, np.ndarray],
                                                          message: str) -> None:
    engine, states = _states("g1_stable_corner", tells=1)
    with pytest.raises(ValueError, match=message):
        engine.loads(_rewrite(engine.dumps(states[0]), **change))


def test_a_truncated_blob_or_another_psets_blob_is_refused() -> None:
    engine, states = _states("g1_stable_corner", tells=1)
    blob = engine.dumps(states[0])
    with pytest.raises(ValueError, match="damaged"):
        engine.loads(blob[: len(blob) // 2])
    other = method_of(load_experiment("gpi_short"))  # GPInfotaxis: another primitive set
    with pytest.raises(ValueError, match="state is for primitive set 'osl', not 'osl_infotaxis'"):
        other.loads(blob)
