"""What one piece of the coordinator's work costs the service:
`python bench/service_ab.py [rounds] [variant]`.

Starts the in-process pool of 2 (L) and two service stacks of 2 local
workers each (A, as shipped, and B, changed by `variant`), all kept warm,
then runs g1_stable_corner for 8 generations on each of the three per round,
in an order rotated over the six permutations. Each run's rate is measured
as `plumeforge bench service` measures it. Prints every round's rates and,
last, one JSON line with the medians of the rounds' A/L, B/L and B/A ratios.

B/A is the figure: both sides are service stacks in the same process, so it
isolates the variant. A/L is lower here than in `plumeforge bench service`
(the idle third stack costs a little), so compare it with B/L only.

Variants (B's store is patched after it is opened):
- `nocommit`: a generation commits only its generation row and the run's
  progress; no individuals, no engine-state blob, no job rows;
- `noinds`: everything but the 500 individuals' rows;
- `shm`: B's SQLite file on /dev/shm (tmpfs) instead of /tmp (ext4);
- `oneblob`: a generation's individuals written as one zlib-compressed
  JSON row (in the trajectories table, kind "inds") instead of 500 rows: the
  cost of a schema that keeps a generation's individuals together;
- `writer`: B's generation commits done by a child process at nice 19 on
  the same file (the commit thread hands it the records and waits): a
  prototype of a store writer off the workers' CPU time.
A diagnostic: none of these is a way to run the service.
"""

from __future__ import annotations

import contextlib
import json
import statistics
import sys
import tempfile
from typing import Any

VARIANTS = ("nocommit", "noinds", "shm", "writer", "oneblob")


def _writer(url: str, conn: Any) -> None:
    """The `writer` variant's child: commit what arrives, answer None or the error."""
    import os

    from services.store import open_store

    os.nice(19)
    store = open_store(url)
    while (args := conn.recv()) is not None:
        try:
            store.commit_generation(*args)
            conn.send(None)
        except Exception as exc:
            conn.send(exc)
    store.close()


def _patch(store: Any, variant: str, stack: contextlib.ExitStack) -> None:
    import multiprocessing
    import threading

    from sqlalchemy import insert, update

    from services.store import _convert as cv
    from services.store._models import GenerationRow, RunRow

    if variant == "noinds":
        store._write_individuals = lambda session, individuals: None
    elif variant == "oneblob":
        import zlib

        import pydantic_core

        from services.store._models import TrajectoryRow

        def one_row(session: Any, individuals: Any) -> None:
            text = pydantic_core.to_json([[i.index, i.payload, i.fitness, i.metrics]
                                          for i in individuals], inf_nan_mode="constants")
            first = individuals[0]
            session.execute(insert(TrajectoryRow), [{
                "run_id": first.run_id, "generation": first.generation, "kind": "inds",
                "index": 0, "data": zlib.compress(text, 1), "steps": 0, "robots": 0,
                "channels": 0, "meta": {}}])

        store._write_individuals = one_row
    elif variant == "nocommit":
        def commit_generation(g: Any, individuals: Any, engine_state: Any,
                              trajectories: Any = None, jobs: Any = None) -> None:
            with store._write() as s:
                s.execute(update(RunRow).where(RunRow.run_id == g.run_id)
                          .values(generations_done=g.generation + 1))
                s.execute(insert(GenerationRow), [cv.generation_row(g)])

        store.commit_generation = commit_generation
    elif variant == "writer":
        ctx = multiprocessing.get_context("spawn")
        here, there = ctx.Pipe()
        child = ctx.Process(target=_writer, args=(str(store._engine.url), there), daemon=True)
        child.start()
        lock = threading.Lock()

        def hand_over(*args: Any) -> None:
            with lock:
                here.send(args)
                err = here.recv()
            if err is not None:
                raise err

        def stop() -> None:
            here.send(None)
            child.join(10)

        stack.callback(stop)
        store.commit_generation = hand_over


def main() -> None:
    from common.config import load_experiment
    from common.evolution import LocalEvaluator
    from plumeforge.cli._bench_service import _local_rate, _service_rate, service_stack

    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 36
    variant = sys.argv[2] if len(sys.argv) > 2 else "nocommit"
    if variant not in VARIANTS:
        raise SystemExit(f"variant must be one of {', '.join(VARIANTS)}, not {variant!r}")
    exp = load_experiment("g1_stable_corner").model_copy(update={"generations": 8})
    with LocalEvaluator(exp, 2) as evaluator, contextlib.ExitStack() as stack:
        a = stack.enter_context(service_stack(2))
        if variant == "shm":
            tempfile.tempdir = "/dev/shm"
        b = stack.enter_context(service_stack(2))
        tempfile.tempdir = None
        _patch(b.store, variant, stack)
        sides = {"L": lambda: _local_rate(exp, evaluator), "A": lambda: _service_rate(exp, a),
                 "B": lambda: _service_rate(exp, b)}
        orders = ("LAB", "BLA", "ABL", "LBA", "ALB", "BAL")
        rates: dict[str, list[float]] = {k: [] for k in sides}
        for r in range(rounds):
            for side in orders[r % len(orders)]:
                rates[side].append(sides[side]())
            print(r, {k: round(v[-1]) for k, v in rates.items()}, flush=True)

    def median_ratio(top: str, bottom: str) -> float:
        return round(statistics.median(x / y for x, y in zip(rates[top], rates[bottom],
                                                              strict=True)), 3)

    print(json.dumps({"variant": variant, "rounds": rounds, "A/L": median_ratio("A", "L"),
                      "B/L": median_ratio("B", "L"), "B/A": median_ratio("B", "A"),
                      "B/A_rounds": [round(y / x, 3) for x, y in zip(rates["A"], rates["B"],
                                                                    strict=True)]}))


if __name__ == "__main__":
    main()
