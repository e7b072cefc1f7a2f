"""Store benchmark: `python bench/store.py [generations] [individuals]` prints ms per commit.

Commits generations of 500 individuals (a realistic genome payload and 5
evaluations' metrics each) to a fresh SQLite file in WAL mode, the way the
coordinator does after every tell, and to the in-memory store. The last line
is one JSON object (sqlite_commit_ms_median, sqlite_commit_ms_p90, ...); the
*_cpu_ms_* figures are this process's CPU time, steadier on a loaded machine.
"""

import json
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

from services.store import (
    GenerationRecord,
    IndividualRecord,
    RunRecord,
    Store,
    TrajectoryRecord,
    open_store,
)


def _individuals(rng: random.Random, generation: int, n: int) -> list[IndividualRecord]:
    out = []
    for i in range(n):
        size = rng.randint(5, 40)
        payload = {"sym": [rng.randint(0, 30) for _ in range(size)],
                   "par": [[rng.random(), None, rng.random()] for _ in range(size)]}
        metrics = [{"fitness": rng.random(), "success": 1.0, "time_s": 120.0 * rng.random(),
                    "distance_m": rng.random()} for _ in range(5)]
        out.append(IndividualRecord("bench", generation, i, payload, rng.random(), metrics))
    return out


def _commit_ms(store: Store, generations: int, n: int) -> tuple[list[float], list[float]]:
    """Wall-clock and this process's CPU ms per commit (CPU time ignores other load)."""
    rng = random.Random(0)
    store.create_run(RunRecord("bench", "bench", {"population": n}, 0, "running", 0.0, 0.0))
    state = rng.randbytes(200_000)  # a population-sized engine state
    times, cpu = [], []
    for g in range(generations):
        inds = _individuals(rng, g, n)
        traj = [TrajectoryRecord("bench", g, "best", 0, rng.randbytes(50_000), (1000, 4, 3))]
        gen = GenerationRecord("bench", g, 0.1, 0.5, 0.4, 20.0, 17, n * 5, 1.0, time.time())
        t0, c0 = time.perf_counter(), time.process_time()
        store.commit_generation(gen, inds, state, traj)
        times.append(1000 * (time.perf_counter() - t0))
        cpu.append(1000 * (time.process_time() - c0))
    store.close()
    return times, cpu


def main() -> None:
    generations = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 500
    result: dict[str, float] = {"individuals": n, "generations": generations}
    with tempfile.TemporaryDirectory() as tmp:
        sqlite = _commit_ms(open_store(Path(tmp) / "bench.db"), generations, n)
    memory = _commit_ms(open_store("memory"), generations, n)
    for name, (times, cpu) in (("sqlite", sqlite), ("memory", memory)):
        result[f"{name}_commit_ms_median"] = round(statistics.median(times), 2)
        result[f"{name}_commit_ms_p90"] = round(sorted(times)[int(0.9 * len(times))], 2)
        result[f"{name}_commit_ms_max"] = round(max(times), 2)
        result[f"{name}_commit_cpu_ms_median"] = round(statistics.median(cpu), 2)
    for key, value in result.items():
        print(f"{key:28s} {value}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
