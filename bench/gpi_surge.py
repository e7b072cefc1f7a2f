"""Why GPInfotaxis Algorithm 4.7 fails in the intermittent world: its surge after the
first detection (docs/fidelity.md, "GPInfotaxis 4.7 and 4.8").

4.7 searches with Infotaxis() until it first senses odour; from then on it only moves
upwind (HSO(644.5) holds for the rest of the episode), wandering ±45° while it senses.
It succeeds only if that surge leads within 0.5 m of the source. This runs 4.7 on the
corner scenario of each environment (with that scenario's Infotaxis parameters, thesis
Table 4.15) and prints, over the validation instances:
- sensed: episodes with a detection; found: successes;
- found | sensed: the surge's success once the plume is met;
- crosswind offset at the first detection: |y - y_source| where it first sensed odour,
  and the share of first detections within the success radius of the source's line;
- detections per 100 s after the first: how often the surging robot meets odour again;
- miss: the closest approach to the source in the episodes that sensed but failed.

    python bench/gpi_surge.py [INSTANCES] [CONTROLLER] [FIELD=VALUE ...]

FIELD=VALUE pairs change every environment (dotted fields, as `plumeforge fidelity
--set`), e.g. sensor.concentration_scale=5e-6.
"""

from __future__ import annotations

import sys

import numpy as np
import yaml

from common.config import load_environment, load_experiment, with_overrides
from common.controllers import Scenario, load_named_controller, validate
from common.evolution import method_of, payload_of_genome
from common.sim import cached_instance


def surge_figures(name: str, environment: str, instances: int,
                  overrides: dict[str, object]) -> dict[str, float]:
    _, genome = load_named_controller(name)
    exp = load_experiment(f"gpi_{environment}_corner")
    ctl = method_of(exp).controller(payload_of_genome(genome))
    env = with_overrides(load_environment(environment), overrides)
    result = validate(ctl, Scenario(env, "corner", 1), instances, keep_trajectories=True)
    offsets, rates, misses, sensed, found_sensed = [], [], [], 0, 0
    for k, (episode, traj) in enumerate(zip(result.episodes, result.trajectories or [],
                                            strict=True)):
        source = cached_instance(env, k).tape.sources[0]
        xy, sensing = traj[:, 0, :2].astype(float), traj[:, 0, 2] > 0
        if not sensing.any():
            continue
        sensed += 1
        found_sensed += bool(episode["success"])
        first = int(np.argmax(sensing))
        offsets.append(abs(xy[first, 1] - source[1]))
        after_s = max(env.dt_s, (len(sensing) - first) * env.dt_s)
        onsets = np.flatnonzero(np.diff(sensing[first:].astype(int)) == 1).size
        rates.append(100.0 * onsets / after_s)
        if not episode["success"]:
            misses.append(float(np.min(np.hypot(*(xy[first:] - source).T))))
    return {"sensed": sensed / instances, "found": result.success_rate,
            "found_given_sensed": found_sensed / max(1, sensed),
            "first_offset_m_median": float(np.median(offsets)) if offsets else float("nan"),
            "first_within_radius": float(np.mean(np.array(offsets) < env.success_radius_m))
            if offsets else 0.0,
            "detections_per_100s_after_first": float(np.median(rates)) if rates else 0.0,
            "miss_m_median": float(np.median(misses)) if misses else float("nan")}


def main() -> None:
    instances = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    name = sys.argv[2] if len(sys.argv) > 2 else "alg_4_7"
    overrides = {k: yaml.safe_load(v) for k, v in (a.split("=", 1) for a in sys.argv[3:])}
    print(f"{name} on the corner scenario, {instances} instances {overrides or ''}")
    for environment in ("stable", "meandering", "intermittent"):
        f = surge_figures(name, environment, instances, overrides)
        print(f"{environment:>12}: sensed {f['sensed']:.0%}  found {f['found']:.0%}  "
              f"found|sensed {f['found_given_sensed']:.0%}  "
              f"offset at first detection {f['first_offset_m_median']:.2f} m "
              f"({f['first_within_radius']:.0%} within the success radius)  "
              f"re-detections {f['detections_per_100s_after_first']:.1f}/100 s  "
              f"miss {f['miss_m_median']:.2f} m")


if __name__ == "__main__":
    main()
