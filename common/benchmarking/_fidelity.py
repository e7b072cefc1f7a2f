"""The fidelity harness: how this world compares with the thesis's (docs/fidelity.md).

Two kinds of figures, both from instances 0..N−1 of each scenario:
- the plume, per thesis environment: the fraction of the arena where odour is
  detectable (a cell detectable in at least `DETECTABLE` of the frames), how
  far downwind of the source that reaches, the plume's half-width at 1, 5, 10
  and 20 m downwind, and the fraction of instances whose plume reaches the
  downwind wall (a detectable cell within 2 m of it);
- the thesis's own controllers (configs/controllers), validated in the
  scenario each was published for: Algorithms 4.1–4.9 as GPInfotaxis with
  the thesis's Table 4.15 parameters (the bundled gpi_* experiments),
  6.1–6.6 in the stable environment, 6.1–6.9 in the wind tunnel (thesis
  6.1), and a random walk as the baseline.

It measures the world as it is configured, or with `world` overrides (dotted
environment fields, e.g. ``{"sensor.filter_alpha": 1.0}``) applied to every
environment: how the readings of docs/fidelity.md were compared.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from common.config import EnvironmentConfig, load_environment, load_experiment, with_overrides
from common.controllers import Scenario, compile_controller, load_named_controller, validate
from common.evolution import method_of, payload_of_genome
from common.sim import cached_instance, plume_maps

__all__ = ["CONTROLLER_SCENARIOS", "DETECTABLE", "PLUME_ENVIRONMENTS", "WIND_TUNNEL",
           "controller_figures", "fidelity_report", "plume_figures"]

DETECTABLE = 0.05  # a cell counts as having detectable odour in at least 5% of the frames
DOWNWIND_M = (1, 5, 10, 20)  # where the half-width is measured, downwind of the source
WALL_M = 2.0  # "reaches the downwind wall": a detectable cell within this of it
PLUME_ENVIRONMENTS = ("stable", "meandering", "intermittent")

# controller: (environment, start region, robots, the GPInfotaxis experiment whose
# Infotaxis parameters it runs with, or None), as the thesis published them
CONTROLLER_SCENARIOS: dict[str, tuple[str, str, int, str | None]] = {
    **{f"alg_4_{k + 1}": (env, start, 1, f"gpi_{env}_{start}")
       for k, (env, start) in enumerate((e, s) for e in PLUME_ENVIRONMENTS
                                        for s in ("corner", "border", "scattered"))},
    "alg_6_1": ("stable", "corner", 1, None), "alg_6_2": ("stable", "border", 1, None),
    "alg_6_3": ("stable", "scattered", 1, None), "alg_6_4": ("stable", "corner", 3, None),
    "alg_6_5": ("stable", "border", 3, None), "alg_6_6": ("stable", "scattered", 3, None),
    "random_walk": ("stable", "corner", 1, None),
}
# thesis 6.1: every chapter-6 controller also ran in the wind tunnel (6.7-6.9 tweaked for it)
WIND_TUNNEL: dict[str, tuple[str, int, str | None]] = {
    "alg_6_1": ("corner", 1, None), "alg_6_2": ("border", 1, None),
    "alg_6_3": ("scattered", 1, None), "alg_6_4": ("corner", 3, None),
    "alg_6_5": ("border", 3, None), "alg_6_6": ("scattered", 3, None),
    "alg_6_7": ("border", 1, None), "alg_6_8": ("border", 3, None),
    "alg_6_9": ("scattered", 1, "gpi_stable_scattered"),
}


World = Mapping[str, Any]  # dotted environment field -> value, for every environment


def _environment(name: str, world: World) -> EnvironmentConfig:
    env = load_environment(name)
    return with_overrides(env, world, "world") if world else env


def _one_plume(env_name: str, seed: int, world: World) -> dict[str, float]:
    env = _environment(env_name, world)
    inst = cached_instance(env, seed)
    maps = plume_maps(inst.tape, inst.world, cell_m=1.0)
    cell = maps.cell_m
    detectable = maps.detection_frequency >= DETECTABLE  # [y, x]
    xs = (np.arange(detectable.shape[1]) + 0.5) * cell
    source_x = float(inst.tape.sources[0][0])
    columns = np.flatnonzero(detectable.any(axis=0))
    out = {"detectable_fraction": float(detectable.mean()),
           "reaches_wall": float(columns.size > 0
                                 and xs[columns[-1]] >= env.arena.width_m - WALL_M),
           "downwind_reach_m": float(max(0.0, xs[columns[-1]] - source_x)
                                     if columns.size else 0.0)}
    for d in DOWNWIND_M:
        i = math.floor((source_x + d) / cell)
        rows = np.flatnonzero(detectable[:, i]) if i < detectable.shape[1] else np.zeros(0)
        out[f"half_width_m_at_{d}m"] = float((rows[-1] - rows[0] + 1) * cell / 2
                                             if rows.size else 0.0)
    return out


def plume_figures(instances: int = 30, world: World | None = None,
                  environments: tuple[str, ...] = PLUME_ENVIRONMENTS) -> dict[str, float]:
    """Per thesis environment, each plume figure's mean over instances 0..instances−1."""
    out: dict[str, float] = {}
    for env in environments:
        rows = [_one_plume(env, seed, world or {}) for seed in range(instances)]
        for key in rows[0]:
            name = "reaches_wall_fraction" if key == "reaches_wall" else key
            out[f"{env}_{name}"] = round(float(np.mean([r[key] for r in rows])), 4)
    return out


def _controller(name: str, gpi: str | None, environment: str) -> Any:
    pset, genome = load_named_controller(name)
    if gpi is None:
        return compile_controller(pset, genome)
    # as the GPInfotaxis method compiles its trees: with its experiment's Infotaxis model
    exp = load_experiment(gpi).model_copy(update={"environment": environment})
    return method_of(exp).controller(payload_of_genome(genome))


def _validated(name: str, environment: str, start: str, robots: int, gpi: str | None,
               instances: int, world: World) -> dict[str, Any]:
    ctl = _controller(name, gpi, environment)
    summary = validate(ctl, Scenario(_environment(environment, world), start, robots),
                       instances).summary()
    return {"success": round(summary["success_rate"], 4),
            "median_s": summary["median_duration_s"]}


def controller_figures(instances: int = 30, world: World | None = None,
                       wind_tunnel: bool = True) -> dict[str, Any]:
    """`<controller>_<environment>_<start>_success` and `..._median_s` of every thesis
    controller in its own scenario, and (`wind_tunnel`) of the chapter-6 ones in the wind
    tunnel."""
    out: dict[str, Any] = {}
    runs = [(n, env, start, robots, gpi)
            for n, (env, start, robots, gpi) in CONTROLLER_SCENARIOS.items()]
    if wind_tunnel:
        runs += [(n, "wind_tunnel", start, robots, gpi)
                 for n, (start, robots, gpi) in WIND_TUNNEL.items()]
    for name, env, start, robots, gpi in runs:
        figures = _validated(name, env, start, robots, gpi, instances, world or {})
        for key, value in figures.items():
            out[f"{name}_{env}_{start}_{key}"] = value
    return out


def fidelity_report(instances: int = 30, world: World | None = None) -> dict[str, Any]:
    """Everything above, with how many instances each figure comes from."""
    return {"instances": instances, "detectable_frequency": DETECTABLE,
            "world": dict(world or {}),
            **plume_figures(instances, world), **controller_figures(instances, world)}
