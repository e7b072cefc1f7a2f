"""Why the service is slower or faster: `python bench/service_decomposition.py [rounds]`.

A generation's rate is 2·U / c on 2 worker processes: U, the share of the
generation's wall time the workers spend evaluating, and c, the wall time
of one evaluation inside a worker. Both stacks are started once (as in
`plumeforge bench service`); each round runs g1_stable_corner for 8
generations locally and through the service, order alternated, and prints
the medians over generations 1-7 of the rate, U and c for each side. The
service's c comes from each job's `seconds` (the `job_done` events), the
local one from timing each chunk inside the pool process.
"""

from __future__ import annotations

import itertools
import statistics
import sys
import time
from concurrent.futures import Future
from typing import Any


def _timed_chunk(exp_json: str, generation: int, chunk: list[tuple[int, Any]]
                 ) -> tuple[list[tuple[int, float]], float]:
    from common.evolution._local import _evaluate_chunk

    t0 = time.perf_counter()
    return _evaluate_chunk(exp_json, generation, chunk), time.perf_counter() - t0


def _local(exp: Any, evaluator: Any) -> list[tuple[float, float, int]]:
    """(wall s, busy s, evaluations) per generation: `evolve` with the evaluator's own
    chunking, each chunk timed inside its pool process."""
    from common.evolution import evolve

    pool = evaluator._pool
    submit = pool.submit
    busy: dict[int, float] = {}

    def timed_submit(fn: Any, exp_json: str, generation: int, chunk: Any) -> Future[Any]:
        plain: Future[Any] = Future()

        def strip(done: Future[Any]) -> None:
            results, seconds = done.result()
            busy[generation] = busy.get(generation, 0.0) + seconds
            plain.set_result(results)

        submit(_timed_chunk, exp_json, generation, chunk).add_done_callback(strip)
        return plain

    setattr(pool, "submit", timed_submit)  # noqa: B010 (a diagnostic's patch)
    try:
        history = evolve(exp, evaluator).history
    finally:
        setattr(pool, "submit", submit)  # noqa: B010
    return [(h.seconds, busy[h.generation], h.evaluations) for h in history[1:]]


def _service(exp: Any, coordinator: Any) -> list[tuple[float, float, int]]:
    events = coordinator.subscribe(100_000)
    try:
        run_id = coordinator.submit(exp)
        coordinator.wait(run_id)
    finally:
        coordinator.unsubscribe(events)
    busy: dict[int, float] = {}
    while not events.empty():
        kind, data = events.get_nowait()
        if kind == "job_done" and data["job_id"].startswith(run_id + "."):
            generation = int(data["job_id"].split(".")[1])
            busy[generation] = busy.get(generation, 0.0) + data["seconds"]
    gens = coordinator.store.list_generations(run_id)
    return [(g.committed_at - before.committed_at, busy[g.generation], g.evaluations)
            for before, g in itertools.pairwise(gens)]


def _summary(rows: list[tuple[float, float, int]]) -> tuple[float, float, float]:
    return (statistics.median(n / w for w, _, n in rows),
            statistics.median(b / (2 * w) for w, b, _ in rows),
            statistics.median(b / n for _, b, n in rows) * 1e3)


def main() -> None:
    from common.config import load_experiment
    from common.evolution import LocalEvaluator
    from plumeforge.cli._bench_service import service_stack

    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 8
    exp = load_experiment("g1_stable_corner").model_copy(update={"generations": 8})
    ratios = []
    with LocalEvaluator(exp, 2) as evaluator, service_stack(2) as coordinator:
        for r in range(rounds):
            if r % 2 == 0:
                local, service = _summary(_local(exp, evaluator)), \
                    _summary(_service(exp, coordinator))
            else:
                service = _summary(_service(exp, coordinator))
                local = _summary(_local(exp, evaluator))
            ratios.append(service[0] / local[0])
            print(f"round {r}: local {local[0]:.0f}/s U={local[1]:.3f} c={local[2]:.3f} ms | "
                  f"service {service[0]:.0f}/s U={service[1]:.3f} c={service[2]:.3f} ms | "
                  f"ratio {ratios[-1]:.3f}", flush=True)
    print(f"median ratio {statistics.median(ratios):.3f}")


if __name__ == "__main__":
    main()
