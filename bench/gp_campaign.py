"""Chapter-3 campaign: SGP vs G1 / GR / GH on Santa Fe and Koza1 (thesis 3.2.2).

Runs every (problem, algorithm) pair for the same trial seeds (seed + i),
then prints the median final-population mean size, the median best train
(and test) fitness, the mean GSynGP steps, the wall time of each campaign,
and Wilcoxon signed-rank tests (paired by seed) of each GSynGP variant
against SGP. One process, one core.

    .venv/bin/python bench/gp_campaign.py --trials 30 --generations 100 --population 500
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path
from typing import Any

from scipy.stats import wilcoxon

from common.gp.benchmarks import run_trial

ALGORITHMS = ("sgp", "g1", "gr", "gh")


def _campaign(problem: str, algorithm: str, args: argparse.Namespace) -> dict[str, Any]:
    t0 = time.perf_counter()
    trials = [run_trial(problem, algorithm, args.generations, args.population,  # type: ignore[arg-type]
                        args.seed + i) for i in range(args.trials)]
    return {
        "problem": problem, "algorithm": algorithm, "wall_s": time.perf_counter() - t0,
        "best_train": [t.best_train for t in trials],
        "best_test": [t.best_test for t in trials],
        "mean_final_size": [t.mean_final_size for t in trials],
        "mean_steps": [t.mean_steps for t in trials],
    }


def _p(x: list[float], y: list[float]) -> str:
    """Two-sided Wilcoxon signed-rank p-value, paired by trial seed."""
    if all(a == b for a, b in zip(x, y, strict=True)):
        return "identical"
    return f"{wilcoxon(x, y).pvalue:.3g}"


def main() -> None:
    """Run the campaign and print its table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", nargs="+", default=["santa_fe", "koza1"])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--generations", type=int, default=100)
    ap.add_argument("--population", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, help="also write every trial's numbers as JSON")
    args = ap.parse_args()

    results = [_campaign(p, a, args) for p in args.problems for a in ALGORITHMS]
    med = statistics.median
    print(f"\n{args.trials} trials (seeds {args.seed}..{args.seed + args.trials - 1}), "
          f"population {args.population}, {args.generations} generations\n")
    print("| problem | algorithm | median final-pop. size | median best train | "
          "median best test | mean GSynGP steps | wall time (s) |")
    print("|---|---|---|---|---|---|---|")
    for r in results:
        tests = [t for t in r["best_test"] if t is not None]
        test = f"{med(tests):.4g}" if tests else "–"
        steps = f"{statistics.mean(r['mean_steps']):.2f}" if r["algorithm"] != "sgp" else "–"
        print(f"| {r['problem']} | {r['algorithm'].upper()} | {med(r['mean_final_size']):.1f} | "
              f"{med(r['best_train']):.4g} | {test} | {steps} | {r['wall_s']:.0f} |")
    print("\nWilcoxon signed-rank vs SGP (two-sided p; paired by seed)\n")
    print("| problem | comparison | best train fitness p | final size p |")
    print("|---|---|---|---|")
    by = {(r["problem"], r["algorithm"]): r for r in results}
    for p in args.problems:
        for a in ALGORITHMS[1:]:
            x, y = by[(p, a)], by[(p, "sgp")]
            print(f"| {p} | {a.upper()} − SGP | {_p(x['best_train'], y['best_train'])} | "
                  f"{_p(x['mean_final_size'], y['mean_final_size'])} |")
    if args.out:
        args.out.write_text(json.dumps({"args": {k: str(v) for k, v in vars(args).items()},
                                        "results": results}, indent=1))


if __name__ == "__main__":
    main()
