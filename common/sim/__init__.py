"""Plume simulator: wind, filaments, sensors, robots (numba kernels).

An environment instance is (EnvironmentConfig, seed), generated once into a
:class:`PlumeTape` and played back by every evaluation; see docs/simulator.md.
"""

from common.sim._filaments import PUFF_NORM, advance_filaments, filament_peak, remove_outside
from common.sim._generate import (
    EnvironmentInstance,
    cached_instance,
    derive_seed,
    draw_sources,
    generate_instance,
    make_world,
    polar_noise,
)
from common.sim._geometry import clearance, raycast
from common.sim._jit import hot_kernel
from common.sim._maps import PlumeMaps, plume_maps
from common.sim._motion import drive_step, goal_steps, motion_budget, turn_steps
from common.sim._scripted import near_source, surge_cast_episode
from common.sim._sensing import (
    anemometer,
    concentration_at,
    sense,
    sensor_output,
    sensor_update,
)
from common.sim._start import episode_start, start_poses, start_rect
from common.sim._tape import NEVER_S, PlumeTape, World, tape_nbytes
from common.sim._wind import (
    BOUNDARY_INFLOW,
    BOUNDARY_NEUMANN,
    BOUNDARY_OUTFLOW,
    grid_shape,
    interpolate_wind,
    stable_substeps,
    wind_substep,
)

__all__ = [
    "BOUNDARY_INFLOW",
    "BOUNDARY_NEUMANN",
    "BOUNDARY_OUTFLOW",
    "NEVER_S",
    "PUFF_NORM",
    "EnvironmentInstance",
    "PlumeMaps",
    "PlumeTape",
    "World",
    "advance_filaments",
    "anemometer",
    "cached_instance",
    "clearance",
    "concentration_at",
    "derive_seed",
    "draw_sources",
    "drive_step",
    "episode_start",
    "filament_peak",
    "generate_instance",
    "goal_steps",
    "grid_shape",
    "hot_kernel",
    "interpolate_wind",
    "make_world",
    "motion_budget",
    "near_source",
    "plume_maps",
    "polar_noise",
    "raycast",
    "remove_outside",
    "sense",
    "sensor_output",
    "sensor_update",
    "stable_substeps",
    "start_poses",
    "start_rect",
    "surge_cast_episode",
    "tape_nbytes",
    "turn_steps",
    "wind_substep",
]
