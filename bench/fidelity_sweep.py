"""Compare readings of the thesis's world: the fidelity figures under world overrides.

    python bench/fidelity_sweep.py [instances=30] [processes=2]

Each variant is a set of dotted environment fields applied to every environment
(common.benchmarking.fidelity_report's `world`); the table shows, per variant,
the stable plume's detectable fraction and downwind-wall fraction and the
success of each thesis controller in its own scenario. docs/fidelity.md shows
the output and what was chosen from it.
"""

from __future__ import annotations

import json
import sys
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from common.benchmarking import CONTROLLER_SCENARIOS, controller_figures, plume_figures

SHIPPED = {"sensor.concentration_scale": 1.0, "sensor.filter_alpha": 0.5,
           "sensor.filter_input": "raw"}
FILTERS = ({"sensor.filter_alpha": 1.0}, {"sensor.filter_alpha": 0.5, "sensor.filter_input":
                                          "saturated"})


def _grid() -> list[dict[str, Any]]:
    """The variants compared: scale × filter (spiral 90°, HSO never, instant turns)."""
    out: list[dict[str, Any]] = [SHIPPED]
    for scale in (1.35e-5, 1.4e-5, 1.45e-5):
        for filt in (*FILTERS, {"sensor.filter_alpha": 0.5, "sensor.filter_input": "raw"}):
            out.append({"sensor.concentration_scale": scale, **filt,
                        "robot.spiral_turn_deg": 90.0})
    return out


VARIANTS = _grid()


def _row(args: tuple[dict[str, Any], int]) -> dict[str, Any]:
    world, n = args
    plume = plume_figures(n, world)
    ctl = controller_figures(n, world, only=tuple(CONTROLLER_SCENARIOS))
    return {"world": world, **plume, **{k: v for k, v in ctl.items() if k.endswith("_success")
                                        and "wind_tunnel" not in k}}


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    procs = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    with ProcessPoolExecutor(procs) as pool:
        rows = list(pool.map(_row, [(v, n) for v in VARIANTS]))
    names = list(CONTROLLER_SCENARIOS)
    print("| world | S det | S wall | M wall | I wall | " + " | ".join(
        c.replace("alg_", "") for c in names) + " |")
    print("|---" * (5 + len(names)) + "|")
    for r in rows:
        label = ", ".join(f"{k.split('.')[-1]}={v}" for k, v in r["world"].items())
        cells = []
        for c in names:
            env, start, _, _ = CONTROLLER_SCENARIOS[c]
            cells.append(f"{r[f'{c}_{env}_{start}_success']:.0%}")
        print(f"| {label} | {r['stable_detectable_fraction']:.0%} | "
              f"{r['stable_reaches_wall_fraction']:.0%} | "
              f"{r['meandering_reaches_wall_fraction']:.0%} | "
              f"{r['intermittent_reaches_wall_fraction']:.0%} | " + " | ".join(cells) + " |")
    with open("build/fidelity_sweep.json", "w") as f:
        json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
