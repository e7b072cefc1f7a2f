"""The evaluation cache: what it answers is what a fresh evaluation gives."""

from __future__ import annotations

import numpy as np
import pytest

from common.config import load_experiment
from common.evolution import EvaluationCache, LocalEvaluator, evolve, method_of, population_sha256


def test_a_plan_evaluates_each_new_key_once_and_fills_in_the_rest() -> None:
    cache: EvaluationCache[float] = EvaluationCache(lambda p: p["k"])
    first = cache.plan([{"k": "a"}, {"k": "b"}, {"k": "a"}, {"k": None}])
    assert first.evaluate == [0, 1, 3] and first.hits == 1
    assert first.complete({0: 1.0, 1: 2.0, 3: 3.0}) == {0: 1.0, 1: 2.0, 2: 1.0, 3: 3.0}
    second = cache.plan([{"k": "b"}, {"k": "c"}, {"k": None}])
    assert second.evaluate == [1, 2] and second.hits == 1
    assert second.complete({1: 4.0, 2: 5.0}) == {0: 2.0, 1: 4.0, 2: 5.0}


def test_a_cached_fitness_is_the_fresh_evaluation_of_any_generation_and_index() -> None:
    """Per-trial poses: an individual scores the same in every generation and at every
    index, and so does its intron-free form, which `evaluation_cache: intron_free` keys
    on."""
    exp = load_experiment("quick").model_copy(update={"population": 24,
                                                      "evaluation_cache": "intron_free"})
    method = method_of(exp)
    payloads = method.ask(method.init())
    simpler = 0
    for i, payload in enumerate(payloads[:12]):
        first = method.evaluate(payload, 0, i)
        later = method.evaluate(payload, 7, 23 - i)
        bare = method.simplified(payload)
        simpler += bare != payload
        assert later.fitness == first.fitness and later.metrics == first.metrics
        assert method.evaluate(bare, 3, 0).fitness == first.fitness
        assert method.cache_key(bare) == method.cache_key(payload)
    assert simpler >= 1  # some of the random trees had introns


def test_per_evaluation_poses_switch_the_cache_off() -> None:
    exp = load_experiment("quick").model_copy(update={"population": 12,
                                                      "start_poses": "per_evaluation"})
    method = method_of(exp)
    payload = method.ask(method.init())[0]
    assert method.cache_key(payload) is None
    fitness = {method.evaluate(payload, g, 0).fitness for g in range(4)}
    assert len(fitness) > 1  # new poses each generation: the same tree scores differently


def test_the_genome_key_tells_apart_what_intron_removal_would_merge() -> None:
    exp = load_experiment("quick").model_copy(update={"population": 24})
    assert exp.evaluation_cache == "genome"  # the default
    method = method_of(exp)
    payload = next(p for p in method.ask(method.init()) if method.simplified(p) != p)
    assert method.cache_key(payload) != method.cache_key(method.simplified(payload))
    off = method_of(exp.model_copy(update={"evaluation_cache": "off"}))
    assert off.cache_key(payload) is None


@pytest.mark.parametrize(("name", "mode"), [("quick", "genome"), ("quick", "intron_free"),
                                            ("ei_short", "genome")])
def test_a_run_with_the_cache_equals_the_run_without(name: str, mode: str,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    exp = load_experiment(name).model_copy(update={"generations": 4, "population": 30,
                                                   "evaluation_cache": mode})
    calls: list[int] = []

    def counting(evaluator: LocalEvaluator):  # type: ignore[no-untyped-def]
        def run(payloads, generation):  # type: ignore[no-untyped-def]
            calls.append(len(payloads))
            return evaluator(payloads, generation)
        return run

    with LocalEvaluator(exp, processes=1) as evaluator:
        cached = evolve(exp, counting(evaluator))
        hits = sum(s.cache_hits for s in cached.history)
        evaluated = sum(calls)
        calls.clear()
        monkeypatch.setattr(type(cached.engine), "cache_key", lambda self, p: None)
        plain = evolve(exp, counting(evaluator))
    assert [s.best_fitness for s in cached.history] == [s.best_fitness for s in plain.history]
    assert population_sha256(cached.engine, cached.state) == population_sha256(plain.engine,
                                                                              plain.state)
    assert hits > 0 and evaluated + hits == sum(calls) == sum(s.evaluations
                                                              for s in plain.history)
    assert all(s.cache_hits == 0 for s in plain.history)
    last = cached.history[-1]
    assert np.isclose(last.cache_hit_rate, last.cache_hits / last.evaluations)
