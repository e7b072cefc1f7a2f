"""Trust but verify (services/coordinator/_verify.py), in this process: the bit-for-bit
comparison, the sampling, and a lying worker thread caught in the generation it lies in,
the run's numbers unchanged. The same over Zenoh with worker processes:
tests/services/test_service_verify.py."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from common.config import load_experiment
from common.evolution import evaluate_payload, method_of, population_sha256
from common.wire import ItemResult, JobItem, JobMessage
from plumeforge.local import LocalWorkers
from services.coordinator import (
    Coordinator,
    InProcessTransport,
    Verifier,
    VerifyPolicy,
    same_result,
)
from services.store import MemoryStore
from tests.services.procs import local_reference, write_experiment
from workers import Worker


def test_same_result_is_bit_for_bit() -> None:
    a = ItemResult(index=3, fitness=0.1 + 0.2, metrics=[{"fitness": 0.5, "time_s": 12.0}])
    assert same_result(a, a.model_copy(deep=True))
    nudged = math.nextafter(a.fitness, 1.0)  # one bit in the last place
    assert not same_result(a, a.model_copy(update={"fitness": nudged}))
    assert not same_result(a, a.model_copy(update={"index": 4}))
    assert not same_result(a, a.model_copy(update={"metrics": [{"fitness": 0.5,
                                                                  "time_s": 12.5}]}))
    assert not same_result(a, a.model_copy(update={"metrics": [{"time_s": 12.0,
                                                                  "fitness": 0.5}]}))
    assert not same_result(a, a.model_copy(update={"metrics": []}))
    assert not same_result(ItemResult(index=0, fitness=0.0), ItemResult(index=0, fitness=-0.0))


@pytest.mark.parametrize("fraction", [0.0, 0.1, 0.5, 1.0])
def test_the_sample_has_the_fraction_asked_for(fraction: float) -> None:
    v = Verifier(VerifyPolicy(fraction=fraction, seed=7))
    n = 20_000
    drawn = sum(v.wanted(new_best=False) for _ in range(n)) / n
    assert abs(drawn - fraction) < 4 * math.sqrt(fraction * (1 - fraction) / n) + 1e-12
    assert v.wanted(new_best=True)  # a new best always
    assert not Verifier(VerifyPolicy(fraction=0.0, new_best=False)).wanted(new_best=True)
    v.close()
    with pytest.raises(ValueError, match=r"in \[0, 1\]"):
        VerifyPolicy(fraction=1.5)


def test_a_wrong_result_is_caught_and_a_right_one_passes(tmp_path: Path) -> None:
    exp = load_experiment(write_experiment(tmp_path, population=10, generations=1))
    payload = method_of(exp).ask(method_of(exp).init())[0]
    job = JobMessage(job_id="r.0.0.x", attempt=1, run_id="r", generation=0,
                     experiment=exp.model_dump_json(), items=[JobItem(index=0, payload=payload)])
    truth = evaluate_payload(job.experiment, 0, 0, payload)
    right = ItemResult(index=0, fitness=truth.fitness, metrics=truth.metrics)
    caught: list[tuple[str, str]] = []
    verdicts: list[bool] = []
    v = Verifier(VerifyPolicy(), on_mismatch=lambda w, why: caught.append((w, why)))
    v.check(job.experiment, 0, job.items[0], right, "honest", verdicts.append)
    v.check(job.experiment, 0, job.items[0], right.model_copy(update={"fitness": 0.0}),
            "liar", verdicts.append)
    v.close(wait=True)
    assert verdicts == [True, False]
    assert [w for w, _ in caught] == ["liar"] and "individual 0 of generation 0" in caught[0][1]
    assert v.counts() == {"checked": 2, "mismatches": 1}


class HalfTruthWorker(Worker):
    """Worker `local-0` reports every fitness at half its value (a better one: a lie that
    pays); the others are honest."""

    def evaluate_item(self, job: JobMessage, item: JobItem) -> ItemResult:
        honest = super().evaluate_item(job, item)
        if self.worker_id != "local-0":
            return honest
        return honest.model_copy(update={"fitness": honest.fitness * 0.5})


def test_a_lying_worker_is_quarantined_in_its_first_generation_and_the_run_is_unchanged(
        tmp_path: Path) -> None:
    path = write_experiment(tmp_path, name="lied_to", population=40, generations=4,
                            evaluations=2)
    reference = local_reference(path)
    exp = load_experiment(path)
    events: list[tuple[str, dict[str, Any]]] = []
    transport = InProcessTransport()
    store = MemoryStore()
    coordinator = Coordinator(store, transport, verify=VerifyPolicy(fraction=0.0))
    queue = coordinator.subscribe()
    workers = LocalWorkers(transport, 3, worker=HalfTruthWorker)
    try:
        run_id = coordinator.submit(exp)
        assert coordinator.wait(run_id, timeout=300).status == "finished"
        while not queue.empty():
            events.append(queue.get_nowait())
        gens = store.list_generations(run_id)
        assert [g.best_fitness for g in gens] == reference["best_fitness"]
        engine = method_of(exp)
        state = engine.loads(store.get_run(run_id).engine_state or b"")
        assert population_sha256(engine, state) == reference["population_sha256"]
        assert list(coordinator.dispatcher.quarantined()) == ["local-0"]
        caught = [d for k, d in events if k == "worker_quarantined"]
        assert caught and caught[0]["worker_id"] == "local-0" and caught[0]["evaluated_again"] > 0
        # within one generation: it was caught in generation 0, the first it worked in
        assert "of generation 0" in caught[0]["why"]
        assert coordinator.snapshot()["verified"]["mismatches"] >= 1
        # the liar's dropped results are not its evaluations: the honest workers' counts
        # add up to the individuals evaluated (those the evaluation cache did not answer)
        counts = {k: w["evaluations"] for k, w in coordinator.snapshot()["workers"].items()}
        evaluated = sum(g.evaluations - g.extra.get("cache_hits", 0) for g in gens)
        assert counts["local-0"] == 0 and sum(counts.values()) == evaluated, counts
        assert {w.worker_id: w.evaluations for w in store.list_workers()}["local-0"] == 0
    finally:
        workers.stop()
        coordinator.close()
