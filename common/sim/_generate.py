"""Generating an environment instance once, deterministically, into a tape.

The generator runs the wind and filament models for a warm-up period (so the
plume is developed when the robots start) and then for the episode's frames,
recording each frame. All noise comes from numba's generator seeded inside
the kernel from the instance seed, so (config, seed) fixes every byte.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from numba import njit

from common._memo import by_identity
from common.config import EnvironmentConfig
from common.sim._filaments import (
    advance_filaments,
    filament_peak,
    filament_reach2,
    remove_outside,
)
from common.sim._tape import NEVER_S, PlumeTape, World, tape_nbytes
from common.sim._wind import (
    BOUNDARY_INFLOW,
    BOUNDARY_NEUMANN,
    BOUNDARY_OUTFLOW,
    grid_shape,
    needs_outflow_edges,
    stable_substeps,
    wind_substep,
)

__all__ = ["EnvironmentInstance", "derive_seed", "generate_instance", "kernel_seed",
           "make_world", "polar_noise"]


def derive_seed(*parts: int) -> int:
    """A 31-bit seed for numba's generator from integer parts (numpy SeedSequence)."""
    return kernel_seed(np.random.SeedSequence([abs(int(p)) for p in parts]))


def kernel_seed(seq: np.random.SeedSequence) -> int:
    """The 31-bit seed for numba's generator that a SeedSequence stands for."""
    return int(seq.generate_state(1)[0] >> 1)


@dataclass(frozen=True)
class EnvironmentInstance:
    """(config, seed) and its tape; `world` is the static part for kernels."""

    config: EnvironmentConfig
    seed: int
    tape: PlumeTape
    world: World

    @property
    def nbytes(self) -> int:
        return tape_nbytes(self.tape)

    @cached_property
    def max_distance_m(self) -> float:
        """D of the fitness functions on this instance (its sources fixed)."""
        return self.config.max_distance_m(self.tape.sources.tolist())


def make_world(config: EnvironmentConfig) -> World:
    """Flatten the static geometry and sensor/robot parameters of a config."""
    rects = [(o.x_min, o.y_min, o.x_max, o.y_max) for o in config.arena.obstacles
             if o.kind == "rect"]
    circles = [(o.x, o.y, o.radius_m) for o in config.arena.obstacles if o.kind == "circle"]
    s, r = config.sensor, config.robot
    fov = math.radians(s.laser_fov_deg)
    offsets = np.zeros(1) if s.laser_beams == 1 else np.linspace(-fov / 2, fov / 2, s.laser_beams)
    return World(
        width_m=config.arena.width_m,
        height_m=config.arena.height_m,
        rects=np.array(rects, dtype=np.float64).reshape(-1, 4),
        circles=np.array(circles, dtype=np.float64).reshape(-1, 3),
        robot_radius_m=r.radius_m,
        max_speed_mps=r.max_speed_mps,
        turn_rate_radps=0.0 if r.turn_rate_radps is None else r.turn_rate_radps,
        influence_m=r.obstacle_influence_m,
        laser_beams=s.laser_beams,
        laser_range_m=s.laser_range_m,
        laser_fov_rad=fov,
        beam_cos=np.cos(offsets),
        beam_sin=np.sin(offsets),
        filter_alpha=s.filter_alpha,
        filter_saturated=s.filter_input == "saturated",
        detection_ngm3=s.detection_threshold_ngm3,
        saturation_ngm3=s.saturation_threshold_ngm3,
        last_detection_s=NEVER_S if s.last_detection_s is None else s.last_detection_s,
        success_radius_m=config.success_radius_m,
        spiral_cos=math.cos(math.radians(r.spiral_turn_deg)),
        spiral_sin=math.sin(math.radians(r.spiral_turn_deg)),
    )


def draw_sources(config: EnvironmentConfig, seed: int) -> np.ndarray:
    """Source positions, uniform in each source's region (fixed for the instance)."""
    rng = np.random.default_rng([seed, 1])
    pts = [(rng.uniform(s.region.x_min, s.region.x_max), rng.uniform(s.region.y_min,
            s.region.y_max)) for s in config.sources]
    return np.array(pts, dtype=np.float64).reshape(-1, 2)


def generate_instance(config: EnvironmentConfig, seed: int) -> EnvironmentInstance:
    """Generate the instance (config, seed): same inputs, byte-identical arrays."""
    sources = draw_sources(config, seed)
    w = config.wind
    ny, nx = grid_shape(config.arena.width_m, config.arena.height_m, w.grid_spacing_m)
    n_sub = stable_substeps(config.dt_s, w.grid_spacing_m, w.diffusivity_m2ps, w.speed_mps)
    f = config.filaments
    scale = config.sensor.concentration_scale
    q_ng = np.array([s.emission_mgps * 1e6 * scale / s.filament_rate_hz
                     for s in config.sources])
    rate = np.array([s.filament_rate_hz for s in config.sources])
    n_warm = round(config.effective_warmup_s / config.dt_s)
    boundary = _BOUNDARIES[w.boundary]
    n_total = n_warm + config.n_steps
    # Wind noise N(0, Wv) for every step and vertex, drawn by numpy's PCG64 (a
    # vectorised ziggurat, ~5x faster than numba's per-draw normal).
    rng = np.random.default_rng([seed, 3])
    polar = w.noise == "polar"
    if w.turbulence_std_mps > 0 or (polar and w.angle_noise_rad > 0):
        wind_noise = rng.standard_normal((n_total, 2, ny, nx))
        if polar:  # [:, 0] turns the vector (rad), [:, 1] changes its speed (m/s)
            wind_noise[:, 0] *= w.angle_noise_rad
            wind_noise[:, 1] *= w.turbulence_std_mps
        else:
            wind_noise *= w.turbulence_std_mps
    else:
        wind_noise = np.zeros((0, 2, ny, nx))
    arrays = _generate(
        derive_seed(seed, 2), wind_noise, n_warm, config.n_steps + 1, config.dt_s,
        config.arena.width_m, config.arena.height_m, w.grid_spacing_m, ny, nx, n_sub,
        w.diffusivity_m2ps, w.speed_mps, boundary, polar, sources, q_ng, rate,
        f.initial_radius_m, f.growth_rate_m2ps, f.random_motion_frac, f.direction_noise_rad,
        f.max_filaments, f.concentration_cutoff_ngm3,
    )
    wind_u, wind_v, offsets, fil_x, fil_y, fil_r, fil_peak, fil_reach2, frame_box = arrays
    _require_finite_wind(wind_u, wind_v, config, seed)
    tape = PlumeTape(config.dt_s, w.grid_spacing_m, wind_u, wind_v, offsets, fil_x, fil_y,
                     fil_r, fil_peak, fil_reach2, frame_box, sources)
    return EnvironmentInstance(config, seed, tape, make_world(config))


_BOUNDARIES = {"inflow": BOUNDARY_INFLOW, "outflow": BOUNDARY_OUTFLOW,
               "neumann": BOUNDARY_NEUMANN}


def _require_finite_wind(wind_u: np.ndarray, wind_v: np.ndarray, config: EnvironmentConfig,
                         seed: int) -> None:
    """Raise ValueError naming the first frame whose wind (m/s) is not finite.

    A diverged wind model must fail here, where it happens, not as NaN
    headings or a division by a zero correlation length inside an episode.
    """
    ok = np.isfinite(wind_u).all(axis=(1, 2)) & np.isfinite(wind_v).all(axis=(1, 2))
    if not ok.all():
        w = config.wind
        hint = ""
        if w.boundary != "outflow" and needs_outflow_edges(w.grid_spacing_m,
                                                           w.diffusivity_m2ps, w.speed_mps):
            hint = ("; a reversed flow entering through an edge can run away on this grid: "
                    "set wind.boundary: outflow (docs/simulator.md)")
        raise ValueError(f"environment {config.name!r}, instance {seed}: the wind model "
                         f"diverged (not finite from frame {int(np.argmin(ok))} of {ok.size})"
                         f"{hint}")


@lru_cache(maxsize=64)
def _cached(config_json: str, seed: int) -> EnvironmentInstance:
    return generate_instance(EnvironmentConfig.model_validate_json(config_json), seed)


@by_identity()
def _config_json(config: EnvironmentConfig) -> str:
    return config.model_dump_json()


def cached_instance(config: EnvironmentConfig, seed: int) -> EnvironmentInstance:
    """LRU-cached :func:`generate_instance` (64 instances, keyed by the config's JSON)."""
    return _cached(_config_json(config), seed)


@njit(cache=True)
def polar_noise(u: np.ndarray, v: np.ndarray, turn: np.ndarray, dspeed: np.ndarray) -> None:
    """Turn each vertex's wind by `turn` rad and add `dspeed` m/s to its speed."""
    for i in range(u.shape[0]):
        for j in range(u.shape[1]):
            speed = math.sqrt(u[i, j] ** 2 + v[i, j] ** 2) + dspeed[i, j]
            angle = math.atan2(v[i, j], u[i, j]) + turn[i, j]
            u[i, j] = speed * math.cos(angle)
            v[i, j] = speed * math.sin(angle)


@njit(cache=True)
def _generate(seed: int, wind_noise: np.ndarray, n_warm: int, n_frames: int, dt: float,
              width: float, height: float, spacing: float, ny: int, nx: int, n_sub: int,
              diffusivity: float, wind_speed: float, boundary: int, polar: bool,
              src_xy: np.ndarray,
              src_q: np.ndarray, src_rate: np.ndarray, r0: float, gamma: float, frac: float,
              dir_noise: float, max_fil: int, cutoff: float) -> tuple[np.ndarray, ...]:
    """Warm up, then record n_frames frames; returns the tape's arrays in field order."""
    np.random.seed(seed)
    u = np.full((ny, nx), wind_speed)
    v = np.zeros((ny, nx))
    tu = np.empty_like(u)
    tv = np.empty_like(v)
    fx = np.empty(max_fil)
    fy = np.empty(max_fil)
    fr2 = np.empty(max_fil)
    fq = np.empty(max_fil)
    n = 0
    acc = np.ones(src_xy.shape[0])  # emit on the very first step
    wind_u = np.empty((n_frames, ny, nx), dtype=np.float32)
    wind_v = np.empty((n_frames, ny, nx), dtype=np.float32)
    offsets = np.zeros(n_frames + 1, dtype=np.int32)
    box = np.empty((n_frames, 4), dtype=np.float32)
    cap = 64 * n_frames
    out = np.empty((5, cap), dtype=np.float32)
    h = dt / n_sub
    for step in range(n_warm + n_frames):
        frame = step - n_warm
        if frame >= 0:  # record the state at t = frame·dt
            wind_u[frame] = u
            wind_v[frame] = v
            start = offsets[frame]
            if start + n > out.shape[1]:
                grown = np.empty((5, max(start + n, 2 * out.shape[1])), dtype=np.float32)
                grown[:, :start] = out[:, :start]
                out = grown
            box[frame] = (np.inf, -np.inf, np.inf, -np.inf)
            for k in range(n):
                r = math.sqrt(fr2[k])
                peak = filament_peak(fq[k], r)
                reach2 = filament_reach2(peak, fr2[k], cutoff)
                out[0, start + k] = fx[k]
                out[1, start + k] = fy[k]
                out[2, start + k] = r
                out[3, start + k] = peak
                out[4, start + k] = reach2
                if reach2 > 0.0:
                    reach = math.sqrt(reach2)
                    box[frame, 0] = min(box[frame, 0], fx[k] - reach)
                    box[frame, 1] = max(box[frame, 1], fx[k] + reach)
                    box[frame, 2] = min(box[frame, 2], fy[k] - reach)
                    box[frame, 3] = max(box[frame, 3], fy[k] + reach)
            offsets[frame + 1] = start + n
            if frame == n_frames - 1:
                break
        # filaments move in the wind of this step, then the wind advances
        noise = np.random.normal(0.0, 1.0, (n, 3))
        advance_filaments(fx, fy, fr2, n, u, v, spacing, dt, gamma, frac, dir_noise, noise)
        n = remove_outside(fx, fy, fr2, fq, n, width, height)
        for _ in range(n_sub):
            wind_substep(u, v, tu, tv, spacing, diffusivity, h, wind_speed, 0.0, boundary)
            u, tu = tu, u
            v, tv = tv, v
        if wind_noise.shape[0] > 0 and polar:  # turn every vertex's wind, change its speed
            polar_noise(u, v, wind_noise[step, 0], wind_noise[step, 1])
        elif wind_noise.shape[0] > 0:  # zero-mean Gaussian noise of std Wv on every vertex
            u += wind_noise[step, 0]
            v += wind_noise[step, 1]
        for s in range(src_xy.shape[0]):
            acc[s] += src_rate[s] * dt
            while acc[s] >= 1.0:
                acc[s] -= 1.0
                if n == max_fil:  # drop the oldest filament
                    fx[: n - 1] = fx[1:n]
                    fy[: n - 1] = fy[1:n]
                    fr2[: n - 1] = fr2[1:n]
                    fq[: n - 1] = fq[1:n]
                    n -= 1
                fx[n] = src_xy[s, 0]
                fy[n] = src_xy[s, 1]
                fr2[n] = r0 * r0
                fq[n] = src_q[s]
                n += 1
    total = offsets[n_frames]
    return (wind_u, wind_v, offsets, out[0, :total].copy(), out[1, :total].copy(),
            out[2, :total].copy(), out[3, :total].copy(), out[4, :total].copy(), box)
