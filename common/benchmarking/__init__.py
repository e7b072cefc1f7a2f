"""Measurements printed by `plumeforge bench ...` and the scripts in bench/."""

from common.benchmarking._eval import bench_eval
from common.benchmarking._infotaxis import bench_infotaxis
from common.benchmarking._sim import bench_sim

__all__ = ["bench_eval", "bench_infotaxis", "bench_sim"]
