"""Where the CPU goes: `python bench/service_cpu.py [generations]`.

Runs g1_stable_corner once with the in-process pool of 2 and once through a
coordinator with 2 local worker processes, and prints, for generations
1 .. N-1, the CPU each thread used per generation (from
/proc/<pid>/task/<tid>/stat, read at two generation ends), the machine's
idle share (/proc/stat) and the rate. CPU rather than wall clock: on a
shared VM it says what each side does, whatever the host does meanwhile.
Linux only. The last line is one JSON object.
"""

from __future__ import annotations

import collections
import json
import multiprocessing
import os
import sys
import time
from typing import Any

_TICK = os.sysconf("SC_CLK_TCK")
Snapshot = tuple[dict[tuple[int, str], tuple[str, float]], list[int], float]


def _snapshot(pids: list[int]) -> Snapshot:
    """(pid, tid) → (thread name, CPU s); /proc/stat's cpu line; the time."""
    threads = {}
    for pid in pids:
        for tid in os.listdir(f"/proc/{pid}/task"):
            try:
                with open(f"/proc/{pid}/task/{tid}/comm") as f:
                    name = f.read().strip()
                with open(f"/proc/{pid}/task/{tid}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:  # the thread ended meanwhile
                continue
            threads[(pid, tid)] = (name, (int(fields[11]) + int(fields[12])) / _TICK)
    with open("/proc/stat") as f:
        cpu = [int(x) for x in f.readline().split()[1:]]
    return threads, cpu, time.time()


def _report(side: str, first: Snapshot, last: Snapshot, generations: int,
            labels: dict[int, str], evaluations: int) -> dict[str, Any]:
    (a, cpu_a, t_a), (z, cpu_z, t_z) = first, last
    per: dict[str, float] = collections.defaultdict(float)
    for key, (name, seconds) in z.items():
        per[f"{labels[key[0]]}:{name}"] += seconds - a.get(key, (name, 0.0))[1]
    busiest = sorted(per.items(), key=lambda kv: -kv[1])
    ticks = [b - a_ for a_, b in zip(cpu_a, cpu_z, strict=True)]
    wall = t_z - t_a
    cpu_ms = {k: round(v / generations * 1e3, 1) for k, v in busiest if v > 0.005}
    out: dict[str, Any] = {"side": side, "generations": generations,
           "evals_per_s": round(evaluations / wall, 1),
           "wall_ms_per_generation": round(wall / generations * 1e3, 1),
           "idle_share": round(ticks[3] / sum(ticks), 3),
           "cpu_ms_per_generation": cpu_ms}
    print(f"{side}: {out['evals_per_s']} evaluations/s, {out['wall_ms_per_generation']} ms "
          f"per generation, machine idle {out['idle_share']:.1%}")
    for k, v in cpu_ms.items():
        print(f"  {k:32s} {v:7.1f} ms CPU per generation")
    return out


def _local(exp: Any) -> dict[str, Any]:
    from common.evolution import LocalEvaluator, evolve

    last = exp.generations - 1
    snaps: dict[int, Snapshot] = {}
    labels: dict[int, str] = {os.getpid(): "main"}
    with LocalEvaluator(exp, 2) as evaluator:
        def on_generation(stats: Any) -> None:
            if stats.generation in (1, last):
                kids = [p.pid for p in multiprocessing.active_children() if p.pid]
                labels.update({pid: f"pool{k}" for k, pid in enumerate(kids)})
                snaps[stats.generation] = _snapshot([os.getpid(), *kids])

        evolve(exp, evaluator, on_generation)
    return _report("local", snaps[1], snaps[last], last - 1, labels,
                   exp.population * (last - 1))


def _service(exp: Any) -> dict[str, Any]:
    from plumeforge.cli._bench_service import service_stack

    last = exp.generations - 1
    snaps: dict[int, Snapshot] = {}

    with service_stack(2) as coordinator:
        workers = [p.pid for p in multiprocessing.active_children() if p.pid]
        pids = [os.getpid(), *workers]
        labels = {os.getpid(): "coordinator",
                  **{pid: f"worker{k}" for k, pid in enumerate(workers)}}
        commit = coordinator.store.commit_generation

        def timed_commit(record: Any, *args: Any) -> None:
            commit(record, *args)
            if record.generation in (1, last):
                snaps[record.generation] = _snapshot(pids)

        coordinator.store.commit_generation = timed_commit
        coordinator.wait(coordinator.submit(exp))
    return _report("service", snaps[1], snaps[last], last - 1, labels,
                   exp.population * (last - 1))


def main() -> None:
    from common.config import load_experiment

    generations = int(sys.argv[1]) if len(sys.argv) > 1 else 12
    exp = load_experiment("g1_stable_corner").model_copy(update={"generations": generations})
    print(json.dumps({"local": _local(exp), "service": _service(exp)}))


if __name__ == "__main__":
    main()
