"""The fidelity harness as Markdown tables (docs/fidelity.md shows its output).

    python bench/fidelity.py [instances=30]

The same figures as `plumeforge fidelity --json`: the plume per thesis
environment, and every thesis controller validated in its own scenario (and
the chapter-6 ones in the wind tunnel).
"""

from __future__ import annotations

import sys

from common.benchmarking import (
    CONTROLLER_SCENARIOS,
    PLUME_ENVIRONMENTS,
    WIND_TUNNEL,
    fidelity_report,
)


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{v:.0%}"


def _s(v: float | None) -> str:
    return "-" if v is None else f"{v:.0f}"


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    r = fidelity_report(n)
    print(f"Plume ({n} instances; a cell is detectable in >= {r['detectable_frequency']:.0%} "
          "of the frames)\n")
    print("| environment | detectable fraction | reaches the downwind wall | reach (m) "
          "| half-width at 1 / 5 / 10 / 20 m (m) |")
    print("|---|---|---|---|---|")
    for env in PLUME_ENVIRONMENTS:
        widths = " / ".join(f"{r[f'{env}_half_width_m_at_{d}m']:.1f}" for d in (1, 5, 10, 20))
        print(f"| {env} | {r[f'{env}_detectable_fraction']:.0%} | "
              f"{r[f'{env}_reaches_wall_fraction']:.0%} | {r[f'{env}_downwind_reach_m']:.1f} "
              f"| {widths} |")
    print(f"\nThesis controllers ({n} instances)\n")
    print("| controller | environment | start | robots | success | median s |")
    print("|---|---|---|---|---|---|")
    rows = [(c, e, s, k) for c, (e, s, k, _) in CONTROLLER_SCENARIOS.items()]
    rows += [(c, "wind_tunnel", s, k) for c, (s, k, _) in WIND_TUNNEL.items()]
    for name, env, start, robots in rows:
        key = f"{name}_{env}_{start}"
        print(f"| {name} | {env} | {start} | {robots} | {_pct(r[key + '_success'])} "
              f"| {_s(r[key + '_median_s'])} |")


if __name__ == "__main__":
    main()
