"""Compare readings of the thesis's world: the fidelity figures under world overrides.

    python bench/fidelity_sweep.py GRID [instances=30] [processes=2]

Each variant is a set of dotted environment fields applied to every environment
(common.benchmarking.fidelity_report's `world`); the table shows, per variant,
the stable plume's detectable fraction, the fraction of instances whose plume
reaches the downwind wall in each environment, and the success of each thesis
controller in its own scenario. The grids are the four sweeps docs/fidelity.md
quotes (about 8 s per variant on 2 cores):

- coarse: the concentration scale from 1 (SI) to 10⁻⁶ (GSLSim's cm), with no
  filter or a 0.5 filter of the concentration clipped at saturation;
- readings: scales 1.5–2.5·10⁻⁵ × filter × HSO start (never, −51 s) × spiral
  turn (60°, 90°);
- turning: scales 1.1–1.4·10⁻⁵ × filter × turn rate (instant, 0.3 rad/s);
- fine: scales 1.35–1.45·10⁻⁵ × filter (none, 0.5 raw, 0.5 clipped).
"""

from __future__ import annotations

import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from common.benchmarking import CONTROLLER_SCENARIOS, controller_figures, plume_figures

EARLIER = {"sensor.concentration_scale": 1.0, "sensor.filter_alpha": 0.5,
           "robot.spiral_turn_deg": 60.0}  # the world plumeforge had before issue 18
NO_FILTER = {"sensor.filter_alpha": 1.0}
CLIPPED = {"sensor.filter_alpha": 0.5, "sensor.filter_input": "saturated"}
RAW_HALF = {"sensor.filter_alpha": 0.5, "sensor.filter_input": "raw"}


def _grids() -> dict[str, list[dict[str, Any]]]:
    spiral60 = {"robot.spiral_turn_deg": 60.0}
    return {
        "coarse": [EARLIER] + [{"sensor.concentration_scale": s, **f, **spiral60}
                               for s in (1.0, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6)
                               for f in (NO_FILTER, CLIPPED)],
        "readings": [EARLIER] + [{"sensor.concentration_scale": s, **f,
                                  "sensor.last_detection_s": last,
                                  "robot.spiral_turn_deg": turn}
                                 for s in (1.5e-5, 2e-5, 2.5e-5) for f in (NO_FILTER, CLIPPED)
                                 for last in (None, -51.0) for turn in (60.0, 90.0)],
        "turning": [EARLIER] + [{"sensor.concentration_scale": s, **f,
                                 "robot.turn_rate_radps": rate}
                                for s in (1.1e-5, 1.2e-5, 1.3e-5, 1.4e-5)
                                for f in (NO_FILTER, CLIPPED) for rate in (None, 0.3)],
        "fine": [EARLIER] + [{"sensor.concentration_scale": s, **f}
                             for s in (1.35e-5, 1.4e-5, 1.45e-5)
                             for f in (NO_FILTER, CLIPPED, RAW_HALF)],
    }


def _row(args: tuple[dict[str, Any], int]) -> dict[str, Any]:
    world, n = args
    plume = plume_figures(n, world)
    ctl = controller_figures(n, world, wind_tunnel=False)
    return {"world": world, **plume, **{k: v for k, v in ctl.items() if k.endswith("_success")}}


def main() -> None:
    grids = _grids()
    if len(sys.argv) < 2 or sys.argv[1] not in grids:
        raise SystemExit(f"usage: fidelity_sweep.py GRID [instances] [processes]; "
                         f"GRID one of {', '.join(grids)}")
    variants = grids[sys.argv[1]]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 30
    procs = int(sys.argv[3]) if len(sys.argv) > 3 else 2
    with ProcessPoolExecutor(procs) as pool:
        rows = list(pool.map(_row, [(v, n) for v in variants]))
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
    out = Path("build") / f"fidelity_sweep_{sys.argv[1]}.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
