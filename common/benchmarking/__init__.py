"""Measurements printed by `plumeforge bench ...`, `plumeforge fidelity` and bench/."""

from common.benchmarking._eval import bench_eval
from common.benchmarking._fidelity import (
    CONTROLLER_SCENARIOS,
    DETECTABLE,
    PLUME_ENVIRONMENTS,
    WIND_TUNNEL,
    controller_figures,
    fidelity_report,
    plume_figures,
)
from common.benchmarking._infotaxis import bench_infotaxis
from common.benchmarking._sim import bench_sim

__all__ = ["CONTROLLER_SCENARIOS", "DETECTABLE", "PLUME_ENVIRONMENTS", "WIND_TUNNEL",
           "bench_eval", "bench_infotaxis", "bench_sim", "controller_figures", "fidelity_report",
           "plume_figures"]
