"""Store benchmark: `python bench/store.py [generations] [individuals] [--postgres-temp]`
prints ms per commit.

Commits generations of 500 individuals (a genome payload in the wire's
compact form, {"sym", "params"}, and 3 evaluations' 9 metrics each, as
g1_stable_corner's) with the generation's 34 job rows (17 done, the next
generation's 17 queued) to a fresh SQLite file in WAL mode, the way the
coordinator does after every tell, and to the in-memory store. The
`sqlite_apart_*` figures upsert the job rows in a second transaction after
the generation's, as the coordinator did until beeb2ec, on a second file. With
`--postgres-temp` the same commits go to a throwaway local PostgreSQL server too
(plumeforge.postgres; the `postgresql_*` figures). The last line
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

from plumeforge.postgres import temp_postgres
from services.store import (
    GenerationRecord,
    IndividualRecord,
    JobRecord,
    RunRecord,
    Store,
    TrajectoryRecord,
    open_store,
)

_METRICS = ("fitness", "success", "time_s", "distance_m", "d_over_D", "t_over_T", "tp_over_t",
            "u", "l")


def _individuals(rng: random.Random, generation: int, n: int) -> list[IndividualRecord]:
    out = []
    for i in range(n):
        size = rng.randint(5, 50)
        payload = {"sym": [rng.randint(0, 9) for _ in range(size)],
                   "params": [300.0 * rng.random() for _ in range(size // 2)]}
        metrics = [{key: rng.random() for key in _METRICS} for _ in range(3)]
        out.append(IndividualRecord("bench", generation, i, payload, rng.random(), metrics))
    return out


def _jobs(generation: int, n: int) -> list[JobRecord]:
    """The job rows the coordinator commits with a generation: its own, done, and the
    next generation's, queued (17 jobs of a 500 population on 2 workers)."""
    per = -(-n // 17)

    def rows(g: int, state: str, worker: str | None, deadline: float | None
             ) -> list[JobRecord]:
        return [JobRecord(f"bench.{g}.{k}", "bench", g, 1, state,  # type: ignore[arg-type]
                          worker, deadline, list(range(k * per, min(n, (k + 1) * per))), 1.0)
                for k in range(17)]

    return rows(generation, "done", "w", 1.0) + rows(generation + 1, "queued", None, None)


def _commit_ms(store: Store, generations: int, n: int, apart: bool = False
               ) -> tuple[list[float], list[float]]:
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
        if apart:
            store.commit_generation(gen, inds, state, traj)
            store.upsert_jobs(_jobs(g, n))
        else:
            store.commit_generation(gen, inds, state, traj, _jobs(g, n))
        times.append(1000 * (time.perf_counter() - t0))
        cpu.append(1000 * (time.process_time() - c0))
    store.close()
    return times, cpu


def main() -> None:
    args = [a for a in sys.argv[1:] if a != "--postgres-temp"]
    generations = int(args[0]) if args else 30
    n = int(args[1]) if len(args) > 1 else 500
    result: dict[str, float] = {"individuals": n, "generations": generations}
    with tempfile.TemporaryDirectory() as tmp:
        sqlite = _commit_ms(open_store(Path(tmp) / "bench.db"), generations, n)
        apart = _commit_ms(open_store(Path(tmp) / "apart.db"), generations, n, apart=True)
    memory = _commit_ms(open_store("memory"), generations, n)
    stores = [("sqlite", sqlite), ("sqlite_apart", apart), ("memory", memory)]
    if "--postgres-temp" in sys.argv:  # a throwaway local server (no fsync: see its module)
        with temp_postgres() as url:
            stores.append(("postgresql", _commit_ms(open_store(url), generations, n)))
    for name, (times, cpu) in stores:
        result[f"{name}_commit_ms_median"] = round(statistics.median(times), 2)
        result[f"{name}_commit_ms_p90"] = round(sorted(times)[int(0.9 * len(times))], 2)
        result[f"{name}_commit_ms_max"] = round(max(times), 2)
        result[f"{name}_commit_cpu_ms_median"] = round(statistics.median(cpu), 2)
    for key, value in result.items():
        print(f"{key:28s} {value}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
