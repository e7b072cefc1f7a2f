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
from tests.services import wrong_workers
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
    v = Verifier(VerifyPolicy(fraction=fraction, probation=0, seed=7))
    n = 20_000
    drawn = sum(v.wanted("w", "run", i // 500, i % 500, new_best=False) for i in range(n)) / n
    assert abs(drawn - fraction) < 4 * math.sqrt(fraction * (1 - fraction) / n) + 1e-12
    assert v.wanted("w", "run", 0, 0, new_best=True)  # a new best always
    assert not Verifier(VerifyPolicy(fraction=0.0, new_best=False, probation=0)).wanted(
        "w", "run", 0, 0, new_best=True)
    v.close()
    with pytest.raises(ValueError, match=r"in \[0, 1\]"):
        VerifyPolicy(fraction=1.5)
    with pytest.raises(ValueError, match=r"probation must be >= 0"):
        VerifyPolicy(probation=-1)


def test_the_sample_is_a_function_of_the_individual_and_the_key() -> None:
    """Which results are checked depends on (run, generation, index) and the key alone,
    not on who hands them in or in which order: an attempt evaluated again is sampled
    alike, and another key samples other results."""
    policy = VerifyPolicy(fraction=0.3, probation=0, seed=11)
    ids = [("run", g, i) for g in range(4) for i in range(200)]
    first = [Verifier(policy).wanted("a", *k, new_best=False) for k in ids]
    backwards = Verifier(policy)
    second = [backwards.wanted("b", *k, new_best=False) for k in reversed(ids)][::-1]
    assert first == second and 0.2 < sum(first) / len(first) < 0.4
    other = [Verifier(VerifyPolicy(fraction=0.3, probation=0, seed=12)).wanted(
        "a", *k, new_best=False) for k in ids]
    assert sum(x != y for x, y in zip(first, other, strict=True)) > 100


def test_each_worker_starts_on_probation() -> None:
    v = Verifier(VerifyPolicy(fraction=0.0, new_best=False, probation=5, seed=1))
    for worker in ("a", "b"):
        assert [v.wanted(worker, "run", 0, i, new_best=False) for i in range(8)] == (
            [True] * 5 + [False] * 3)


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
    pays) and leaves the metrics it comes from as they are; the others are honest."""

    def evaluate_item(self, job: JobMessage, item: JobItem) -> ItemResult:
        honest = super().evaluate_item(job, item)
        if self.worker_id != "local-0":
            return honest
        return honest.model_copy(update={"fitness": honest.fitness * 0.5})


class PatientLiar(wrong_workers.PatientLiar):
    """Worker `local-0` lies as tests.services.wrong_workers's patient liar does, on a fifth
    of its results; the others are honest."""

    share = 0.2

    def lies(self, job: JobMessage, item: JobItem, honest: ItemResult) -> bool:
        return self.worker_id == "local-0" and super().lies(job, item, honest)


def test_a_result_that_contradicts_its_metrics_quarantines_its_worker_at_once(
        tmp_path: Path) -> None:
    path = write_experiment(tmp_path, name="lied_to", population=40, generations=4,
                            evaluations=2)
    reference = local_reference(path)
    exp = load_experiment(path)
    store = MemoryStore()
    transport = InProcessTransport()
    # no sampling at all: the per-result check alone catches this liar
    coordinator = Coordinator(store, transport, verify=VerifyPolicy(fraction=0.0, probation=0,
                                                                    new_best=False))
    queue = coordinator.subscribe()
    workers = LocalWorkers(transport, 3, worker=HalfTruthWorker)
    try:
        run_id = coordinator.submit(exp)
        assert coordinator.wait(run_id, timeout=300).status == "finished"
        events = _drain(queue)
        gens = store.list_generations(run_id)
        assert [g.best_fitness for g in gens] == reference["best_fitness"]
        engine = method_of(exp)
        state = engine.loads(store.get_run(run_id).engine_state or b"")
        assert population_sha256(engine, state) == reference["population_sha256"]
        assert list(coordinator.dispatcher.quarantined()) == ["local-0"]
        caught = [d for k, d in events if k == "worker_quarantined"]
        assert caught and caught[0]["worker_id"] == "local-0"
        assert "of generation 0" in caught[0]["why"] and "is not the mean" in caught[0]["why"]
        assert coordinator.verifier.counts()["checked"] == 0
        assert not [d for k, d in events if k == "run_rewound"]
        # the liar's refused results are not its evaluations: the honest workers' counts
        # add up to the individuals evaluated (those the evaluation cache did not answer)
        counts = {k: w["evaluations"] for k, w in coordinator.snapshot()["workers"].items()}
        evaluated = sum(g.evaluations - g.extra.get("cache_hits", 0) for g in gens)
        assert counts["local-0"] == 0 and sum(counts.values()) == evaluated, counts
        assert {w.worker_id: w.evaluations for w in store.list_workers()}["local-0"] == 0
    finally:
        workers.stop()
        coordinator.close()


def test_a_liar_caught_late_takes_the_run_back_and_it_ends_as_an_honest_run(
        tmp_path: Path) -> None:
    """Lies that agree with their metrics and escaped the sample reached populations; once
    one is caught, the run goes back to the first generation holding an unchecked result
    of the liar, and ends with exactly the undisturbed run's population."""
    path = write_experiment(tmp_path, name="lied_to_late", population=40, generations=6,
                            evaluations=2)
    reference = local_reference(path)
    exp = load_experiment(path)
    store = MemoryStore()
    transport = InProcessTransport()
    coordinator = Coordinator(store, transport, verify=VerifyPolicy(fraction=0.5, probation=0,
                                                                    new_best=False, seed=3))
    queue = coordinator.subscribe()
    workers = LocalWorkers(transport, 3, worker=PatientLiar)
    try:
        run_id = coordinator.submit(exp)
        assert coordinator.wait(run_id, timeout=300).status == "finished"
        events = _drain(queue)
        caught = [d for k, d in events if k == "worker_quarantined"]
        assert [d["worker_id"] for d in caught] == ["local-0"]
        assert caught[0]["evaluated_again"] > 0  # its dropped results, no longer counted
        rewound = [d for k, d in events if k == "run_rewound"]
        assert len(rewound) == 1 and rewound[0]["discarded"] >= 1
        # it goes back to before the generation the lie was caught in
        caught_in = int(caught[0]["why"].split(" of generation ")[1].split(":")[0])
        assert rewound[0]["generation"] < caught_in
        gens = store.list_generations(run_id)
        assert [g.generation for g in gens] == list(range(6))
        assert [g.best_fitness for g in gens] == reference["best_fitness"]
        engine = method_of(exp)
        state = engine.loads(store.get_run(run_id).engine_state or b"")
        assert population_sha256(engine, state) == reference["population_sha256"]
    finally:
        workers.stop()
        coordinator.close()


def _drain(queue: Any) -> list[tuple[str, dict[str, Any]]]:
    events = []
    while not queue.empty():
        events.append(queue.get_nowait())
    return events
