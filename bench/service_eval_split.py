"""Where an evaluation's time goes:
`python bench/service_eval_split.py [rounds] [processes] [warm]`.

Each individual's evaluation is split into the numba episode kernel
(`_episode_arrays`, which releases the GIL) and the Python around it
(compiling the controller, start poses, fitness terms, metrics). Both are
timed in wall clock and in thread CPU inside the evaluating processes: the
in-process pool's and the service's workers. Both stacks are started once;
each round runs g1_stable_corner for 8 generations on each, generation 0
excluded. Per individual, in ms. With `processes` 1, a pool of one process
and one service worker leave a core free for the coordinator.

`warm` is how the service workers warm up: `quick` (the default, what
`plumeforge worker` does: one evaluation of quick.yaml), `same` (one
evaluation of g1_stable_corner, as the pool's processes do), `clear` (quick,
then its environment instance dropped) or `none`.

A diagnostic: it wraps two internal functions in the evaluating processes.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

_TOTALS = {"kernel_wall": 0.0, "kernel_cpu": 0.0, "all_wall": 0.0, "all_cpu": 0.0, "n": 0}


def _wrap_kernel() -> None:
    import common.controllers._episode as episode

    kernel = episode._episode_arrays
    if getattr(kernel, "_timed", False):
        return

    def timed(*args: Any) -> Any:
        t0, c0 = time.perf_counter(), time.thread_time()
        out = kernel(*args)
        _TOTALS["kernel_wall"] += time.perf_counter() - t0
        _TOTALS["kernel_cpu"] += time.thread_time() - c0
        return out

    timed._timed = True  # type: ignore[attr-defined]
    setattr(episode, "_episode_arrays", timed)  # noqa: B010 (a diagnostic's patch)


def _account(generation: int, t0: float, c0: float, n: int, side: str, out: str) -> None:
    if generation == 0:  # warm-up: start counting after it
        for key in _TOTALS:
            _TOTALS[key] = 0 if key == "n" else 0.0
        return
    _TOTALS["all_wall"] += time.perf_counter() - t0
    _TOTALS["all_cpu"] += time.thread_time() - c0
    _TOTALS["n"] += n
    Path(out, f"{side}-{os.getpid()}.json").write_text(json.dumps(_TOTALS))


def pool_chunk(out: str, exp_json: str, generation: int, chunk: list[tuple[int, Any]]
               ) -> list[tuple[int, float]]:
    from common.evolution._local import _evaluate_chunk

    _wrap_kernel()
    t0, c0 = time.perf_counter(), time.thread_time()
    results = _evaluate_chunk(exp_json, generation, chunk)
    _account(generation, t0, c0, len(chunk), "local", out)
    return results


def _warm_up(how: str) -> Any:
    import gc

    import workers._worker as worker
    from common.config import load_experiment
    from common.evolution._local import _warm
    from common.sim._generate import _cached

    def clear() -> None:
        worker.warm_up()
        _cached.cache_clear()
        gc.collect()

    return {"quick": worker.warm_up, "none": lambda: None, "clear": clear,
            "same": lambda: _warm(load_experiment("g1_stable_corner").model_dump_json())}[how]


def worker_target(out: str, warm: str, connect: str, prefix: str, processes: int,
                  **kw: Any) -> None:
    import workers._worker as worker

    _wrap_kernel()
    setattr(worker, "warm_up", _warm_up(warm))  # noqa: B010
    evaluate = worker.Worker.evaluate

    def timed(self: Any, job: Any) -> Any:
        t0, c0 = time.perf_counter(), time.thread_time()
        result = evaluate(self, job)
        _account(job.generation, t0, c0, len(job.items), "service", out)
        return result

    setattr(worker.Worker, "evaluate", timed)  # noqa: B010
    worker.worker_main(connect, prefix, processes, **kw)


def _collect(out: Path, side: str) -> str:
    totals = dict.fromkeys(_TOTALS, 0.0)
    for path in out.glob(f"{side}-*.json"):
        for key, value in json.loads(path.read_text()).items():
            totals[key] += value
        path.unlink()
    n = totals["n"]
    k_w, k_c = totals["kernel_wall"] / n * 1e3, totals["kernel_cpu"] / n * 1e3
    p_w, p_c = totals["all_wall"] / n * 1e3 - k_w, totals["all_cpu"] / n * 1e3 - k_c
    return (f"kernel wall {k_w:.3f} cpu {k_c:.3f} | python wall {p_w:.3f} cpu {p_c:.3f} "
            f"({int(n)} individuals)")


def main() -> None:
    import functools

    import workers._pool as pool
    from common.config import load_experiment
    from common.evolution import LocalEvaluator, evolve
    from common.evolution._local import _warm
    from plumeforge.cli._bench_service import service_stack

    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 4
    processes = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    warm = sys.argv[3] if len(sys.argv) > 3 else "quick"
    if warm not in ("quick", "same", "clear", "none"):
        raise SystemExit(f"warm must be quick, same, clear or none, not {warm!r}")
    exp = load_experiment("g1_stable_corner").model_copy(update={"generations": 8})
    with tempfile.TemporaryDirectory() as out:
        setattr(pool, "worker_main", functools.partial(worker_target, out, warm))  # noqa: B010
        with LocalEvaluator(exp, 2) as evaluator, service_stack(processes) as coordinator:
            assert evaluator._pool is not None
            evaluator._pool.shutdown()
            evaluator._pool = ProcessPoolExecutor(
                processes, mp_context=multiprocessing.get_context("spawn"),
                initializer=_warm, initargs=(evaluator.exp_json,))
            submit = evaluator._pool.submit
            setattr(evaluator._pool, "submit",  # noqa: B010
                    lambda fn, *args: submit(pool_chunk, out, *args))
            for r in range(rounds):
                evolve(exp, evaluator)
                print(f"round {r} local   {_collect(Path(out), 'local')}", flush=True)
                coordinator.wait(coordinator.submit(exp))
                time.sleep(0.3)  # the last job's totals are written after its result
                print(f"round {r} service {_collect(Path(out), 'service')}", flush=True)


if __name__ == "__main__":
    main()
