"""Our campaign's p-values next to the thesis's, pair by pair (docs/reproduction.md).

    python bench/reproduction_tables.py docs/reproduction/ch4_methods_corner
    python bench/reproduction_tables.py docs/reproduction/ch5_teams_corner

Reads the report directory's stats.json and prints, per compared metric and pair, the
thesis's p-value (its tables for the corner start region, transcribed below) and ours,
each marked `*` when significant at the thesis's Bonferroni-corrected alpha, with our
medians, so that the direction of a difference can be read too. The thesis prints no
medians (its figures are boxplots), so those are ours only.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

ENVIRONMENTS = ("stable", "meandering", "intermittent")

# (metric, pair) -> p-values for stable, meandering, intermittent at the corner start;
# None where the thesis ran no pairwise test (its Friedman test did not reject)
THESIS: dict[tuple[str, str, str], tuple[float | None, ...]] = {
    # Tables 4.18 (IDB/EI/G) and 4.24 (G/EI/GPI): success rates
    ("success_rate", "IDB", "EI"): (4.97e-05, 1.68e-06, 3.85e-04),
    ("success_rate", "IDB", "G"): (8.81e-06, 2.53e-06, 9.84e-03),
    ("success_rate", "EI", "G"): (3.93e-01, 3.61e-01, 4.55e-03),
    ("success_rate", "G", "GPI"): (5.51e-06, 2.01e-06, 1.40e-05),
    ("success_rate", "EI", "GPI"): (4.42e-06, 2.52e-06, 1.67e-02),
    # Tables 4.21 and 4.27: durations of the successful searches
    ("median_duration_s", "IDB", "EI"): (1.73e-06, 1.73e-06, 6.98e-06),
    ("median_duration_s", "IDB", "G"): (1.73e-06, 1.73e-06, 2.83e-04),
    ("median_duration_s", "EI", "G"): (1.73e-06, 9.32e-06, 1.75e-02),
    ("median_duration_s", "G", "GPI"): (1.49e-05, 4.73e-06, 1.06e-04),
    ("median_duration_s", "EI", "GPI"): (8.94e-04, 1.31e-01, 1.25e-01),
    # Table 5.3: G1 against G1toN, success rates
    ("success_rate", "G1", "G1to3"): (1.70e-06, 1.72e-06, 4.92e-06),
    ("success_rate", "G1", "G1to5"): (1.72e-06, 1.72e-06, 1.73e-06),
    ("success_rate", "G1", "G1to10"): (1.72e-06, 1.71e-06, 1.71e-06),
    ("success_rate", "G1to3", "G1to5"): (8.41e-04, 3.18e-05, 2.55e-05),
    ("success_rate", "G1to3", "G1to10"): (7.56e-06, 5.57e-06, 1.72e-06),
    ("success_rate", "G1to5", "G1to10"): (3.71e-05, 1.43e-05, 5.54e-06),
    # Table 5.6: durations (intermittent: Friedman 5.37e-02, no pairwise test)
    ("median_duration_s", "G1", "G1to3"): (7.52e-02, 3.61e-03, None),
    ("median_duration_s", "G1", "G1to5"): (1.48e-04, 1.49e-05, None),
    ("median_duration_s", "G1", "G1to10"): (5.22e-06, 1.92e-06, None),
    ("median_duration_s", "G1to3", "G1to5"): (3.59e-04, 4.11e-03, None),
    ("median_duration_s", "G1to3", "G1to10"): (3.52e-06, 7.69e-06, None),
    ("median_duration_s", "G1to5", "G1to10"): (1.71e-03, 2.83e-04, None),
    # Tables 5.9 and 5.12: the cooperative teams G_N (here GNc) against G1toN
    ("success_rate", "G3c", "G1to3"): (1.91e-03, 2.38e-01, 3.71e-01),
    ("success_rate", "G5c", "G1to5"): (7.48e-04, 3.92e-02, 2.34e-01),
    ("success_rate", "G10c", "G1to10"): (9.18e-01, 4.23e-02, 9.82e-01),
    ("median_duration_s", "G3c", "G1to3"): (6.44e-01, 1.59e-01, 8.29e-01),
    ("median_duration_s", "G5c", "G1to5"): (7.66e-01, 9.59e-01, 8.94e-01),
    ("median_duration_s", "G10c", "G1to10"): (6.88e-01, 3.39e-01, 5.32e-03),
}

# the thesis's corrected alpha for a pair (0.05 / the pairs of its table)
ALPHA = {3: 0.05 / 3, 4: 0.05 / 6}
COOPERATION_ALPHA = 0.05 / 3  # Table 5.9/5.12: three pairs


def _thesis(metric: str, a: str, b: str) -> tuple[float | None, ...] | None:
    return THESIS.get((metric, a, b)) or THESIS.get((metric, b, a))


def _p(p: float | None, alpha: float) -> str:
    if p is None:
        return "—"
    return f"**{p:.2e}**" if p < alpha else f"{p:.2e}"


def tables(stats: list[dict[str, Any]]) -> str:
    """A Markdown table per (levels, metric): rows = pairs, columns = environments."""
    out: list[str] = []
    sections: dict[tuple[tuple[str, ...], str], dict[str, dict[str, Any]]] = {}
    for a in stats:
        key = (tuple(a["levels"]), a["metric"])
        sections.setdefault(key, {})[a["group"].get("environment", "all")] = a
    for (levels, metric), by_env in sections.items():
        alpha = ALPHA.get(len(levels), COOPERATION_ALPHA)
        envs = [e for e in ENVIRONMENTS if e in by_env]
        out.append(f"**{metric}, {' / '.join(levels)}** (bold: p < {alpha:.3g}, the thesis's "
                   "corrected alpha)\n")
        out.append("| pair | " + " | ".join(f"{e}: thesis | {e}: here" for e in envs) + " |")
        out.append("|---|" + "---:|---:|" * len(envs))
        pairs = [(x, y) for i, x in enumerate(levels) for y in levels[i + 1:]]
        for x, y in pairs:
            cells = []
            thesis = _thesis(metric, x, y)
            for e in envs:
                ours = next((r["p"] for r in by_env[e]["pairwise"] if {r["a"], r["b"]} == {x, y}),
                            None)
                theirs = None if thesis is None else thesis[ENVIRONMENTS.index(e)]
                cells.append(f"{_p(theirs, alpha)} | {_p(ours, alpha)}")
            out.append(f"| {x} − {y} | " + " | ".join(cells) + " |")
        medians = " · ".join(
            f"{e}: " + ", ".join(f"{lv} {_median(by_env[e]['medians'].get(lv))}"
                                 for lv in levels) for e in envs)
        omnibus = " · ".join(f"{e}: {_p(by_env[e]['omnibus_p'], 0.05)}" for e in envs)
        out.append(f"\nOur medians: {medians}. Our Friedman p: {omnibus} (n = "
                   f"{min(by_env[e]['n'] for e in envs)} paired trials).\n")
    return "\n".join(out)


def _median(value: float | None) -> str:
    return "—" if value is None else f"{value:.3g}"


def main() -> None:
    directory = Path(sys.argv[1])
    print(tables(json.loads((directory / "stats.json").read_text())))


if __name__ == "__main__":
    main()
