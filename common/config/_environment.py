"""Environment configuration: arena, wind, odour sources, sensors, robots.

Every number has its unit in the field name and the range a person may use;
defaults are the thesis's stable environment (Table 4.1). Instances of the
same config differ only by their seed (source position, wind and filament
noise).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = [
    "ArenaConfig",
    "CircleObstacle",
    "EnvironmentConfig",
    "FilamentConfig",
    "Rect",
    "RectObstacle",
    "RobotConfig",
    "SensorConfig",
    "SourceConfig",
    "WindConfig",
]

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Rect(_Model):
    """Axis-aligned rectangle [x_min, x_max] × [y_min, y_max] in metres."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    @model_validator(mode="after")
    def _ordered(self) -> Rect:
        if self.x_max < self.x_min:
            raise ValueError(f"x_max ({self.x_max}) must be >= x_min ({self.x_min})")
        if self.y_max < self.y_min:
            raise ValueError(f"y_max ({self.y_max}) must be >= y_min ({self.y_min})")
        return self


class RectObstacle(Rect):
    """A solid rectangular obstacle."""

    kind: Literal["rect"] = "rect"


class CircleObstacle(_Model):
    """A solid circular obstacle centred at (x, y) m."""

    kind: Literal["circle"] = "circle"
    x: float
    y: float
    radius_m: Positive


class ArenaConfig(_Model):
    """The rectangle [0, width_m] × [0, height_m]; wind blows towards +x."""

    width_m: Annotated[float, Field(gt=0, le=1000)] = 40.0
    height_m: Annotated[float, Field(gt=0, le=1000)] = 40.0
    obstacles: list[Annotated[RectObstacle | CircleObstacle, Field(discriminator="kind")]] = []


class WindConfig(_Model):
    """Farrell et al. (2002) wind field on a vertex grid (thesis 2.1.1.1)."""

    speed_mps: Annotated[float, Field(ge=0, le=20)] = 0.5  # W_s, initial / inflow speed along +x
    turbulence_std_mps: Annotated[float, Field(ge=0, le=5)] = 0.001  # W_v, per step per vertex
    grid_spacing_m: Annotated[float, Field(gt=0.05, le=100)] = 2.8  # Δg
    diffusivity_m2ps: Annotated[float, Field(ge=0, le=100)] = 8.0  # K_x
    # the upwind column held at the inflow wind, the other edges copying their inner
    # neighbours ("inflow"), or copying only flow that leaves the arena ("outflow": a
    # normal component that would enter is held at 0), or every edge copying ("neumann");
    # docs/simulator.md, "Wind boundaries"
    boundary: Literal["inflow", "outflow", "neumann"] = "inflow"
    # the meandering noise of each step (thesis 2.1.1.1: "zero-mean Gaussian noises [added]
    # to the wind velocity vectors"): N(0, W_v) on u and on v ("components"), or the
    # vector turned by N(0, angle_noise_rad) and its speed changed by N(0, W_v) ("polar",
    # as the author's public generator does); docs/fidelity.md, "Wind noise"
    noise: Literal["components", "polar"] = "components"
    angle_noise_rad: Annotated[float, Field(ge=0, le=3.2)] = 0.075


class FilamentConfig(_Model):
    """Filament dispersion (thesis 2.1.1.2)."""

    initial_radius_m: Annotated[float, Field(gt=0, le=10)] = 0.0316  # R0
    growth_rate_m2ps: Annotated[float, Field(ge=0, le=10)] = 0.02  # γ
    random_motion_frac: Annotated[float, Field(ge=0, le=5)] = 0.05  # std / local wind speed
    direction_noise_rad: Annotated[float, Field(ge=0, le=3.2)] = 0.0
    max_filaments: Annotated[int, Field(ge=1, le=100_000)] = 4096
    concentration_cutoff_ngm3: Annotated[float, Field(gt=0, le=1.0)] = 1e-3


class SourceConfig(_Model):
    """One odour source, its position drawn uniformly in `region` per instance."""

    region: Rect = Rect(x_min=8.0, x_max=14.0, y_min=19.2, y_max=21.2)
    emission_mgps: Annotated[float, Field(gt=0, le=1e6)] = 2.47  # Q̄
    filament_rate_hz: Annotated[float, Field(gt=0, le=100)] = 1.0  # F_r


class SensorConfig(_Model):
    """Gas sensor (low-pass, thresholds; thesis 2.1.1.3) and laser range finder.

    The readings of what the thesis leaves open are named options (docs/fidelity.md):
    `concentration_scale`, `filter_alpha`, `filter_input` and `last_detection_s`.
    """

    # multiplies every filament's concentration: 1 reads the thesis's Q̄ (mg/s) and
    # thresholds (ng/m³) as SI units, whose stable plume reaches the downwind wall in every
    # instance; 1.4e-5 (the default) is the largest scale at which it does so in a minority,
    # as the thesis describes; docs/fidelity.md, "Concentration scale"
    concentration_scale: Annotated[float, Field(gt=0, le=1)] = 1.4e-5
    # the low-pass filter's α (thesis eq. 2.12 gives none; the author's code configures
    # 1.0): 1 is no filter
    filter_alpha: Annotated[float, Field(gt=0, le=1)] = 1.0
    # what the low-pass filters: the concentration as it is ("raw"), or clipped at the
    # saturation threshold first ("saturated"), as a sensor that saturates would
    filter_input: Literal["raw", "saturated"] = "raw"
    # when the robot last sensed odour at t = 0 (s; negative = before the start); None:
    # never, so HSO(t) is false until the first detection (thesis 6.2, Algorithm 6.2)
    last_detection_s: Annotated[float | None, Field(ge=-36_000, le=0)] = None
    detection_threshold_ngm3: Annotated[float, Field(ge=0)] = 10.0  # D_t
    saturation_threshold_ngm3: Annotated[float, Field(gt=0)] = 500.0  # S_t
    laser_beams: Annotated[int, Field(ge=1, le=360)] = 9
    laser_range_m: Annotated[float, Field(gt=0, le=100)] = 2.0
    laser_fov_deg: Annotated[float, Field(gt=0, le=360)] = 180.0

    @model_validator(mode="after")
    def _thresholds(self) -> SensorConfig:
        if self.saturation_threshold_ngm3 <= self.detection_threshold_ngm3:
            raise ValueError(
                f"saturation_threshold_ngm3 ({self.saturation_threshold_ngm3}) must be > "
                f"detection_threshold_ngm3 ({self.detection_threshold_ngm3})"
            )
        return self


class RobotConfig(_Model):
    """Circular differential-drive robot (thesis 4.1)."""

    radius_m: Annotated[float, Field(gt=0, le=5)] = 0.08
    max_speed_mps: Annotated[float, Field(gt=0, le=10)] = 0.5
    # how fast the robot turns in place before it moves; None: at once (it faces its
    # direction of motion within the step); docs/fidelity.md, "Kinematics"
    turn_rate_radps: Annotated[float | None, Field(gt=0, le=100)] = None
    obstacle_influence_m: Annotated[float, Field(gt=0, le=10)] = 0.6
    # the turn between a spiral's consecutive segments: 90°, a rectilinear spiral (thesis
    # 4.2: "makes a rectilinear spiral"); 60° closes the 6 segments of a spiral with
    # dis_inc = 0 into a hexagon (the earlier default); docs/fidelity.md, "Spiral"
    spiral_turn_deg: Annotated[float, Field(gt=0, lt=180)] = 90.0


class EnvironmentConfig(_Model):
    """A whole environment: instances are (this config, an instance seed)."""

    name: Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.-]+$")]
    description: str = ""
    arena: ArenaConfig = ArenaConfig()
    wind: WindConfig = WindConfig()
    filaments: FilamentConfig = FilamentConfig()
    sources: Annotated[list[SourceConfig], Field(min_length=1, max_length=16)] = [SourceConfig()]
    sensor: SensorConfig = SensorConfig()
    robot: RobotConfig = RobotConfig()
    dt_s: Annotated[float, Field(gt=0, le=10)] = 0.5
    time_limit_s: Annotated[float, Field(gt=0, le=36_000)] = 600.0
    warmup_s: Annotated[float | None, Field(ge=0, le=36_000)] = None
    success_radius_m: Annotated[float, Field(gt=0, le=100)] = 0.5
    start_regions: dict[str, Annotated[list[Rect], Field(min_length=1)]] = {}
    # D of the fitness functions: the largest distance from the instance's source to a
    # point of the arena (thesis 4.2.1.1), or the arena's diagonal (the earlier default)
    fitness_distance: Literal["farthest_from_source", "diagonal"] = "farthest_from_source"

    @model_validator(mode="after")
    def _inside_arena(self) -> EnvironmentConfig:
        w, h = self.arena.width_m, self.arena.height_m
        for i, src in enumerate(self.sources):
            _check_inside(f"sources.{i}.region", src.region, w, h)
        for name, regions in self.start_regions.items():
            for i, rect in enumerate(regions):
                _check_inside(f"start_regions.{name}.{i}", rect, w, h)
        return self

    @property
    def n_steps(self) -> int:
        """Control steps in one episode (time limit / Δt)."""
        return round(self.time_limit_s / self.dt_s)

    @property
    def effective_warmup_s(self) -> float:
        """Plume spin-up before t = 0: given, or 1.5 arena crossings at the inflow speed."""
        if self.warmup_s is not None:
            return self.warmup_s
        speed = max(self.wind.speed_mps, 0.1)
        return round(1.5 * self.arena.width_m / speed / self.dt_s) * self.dt_s

    def max_distance_m(self, sources: Sequence[Sequence[float]]) -> float:
        """D of the fitness functions for an instance whose sources are at `sources` (m):
        the largest distance from a source to a corner of the arena (with one source, the
        largest possible distance to it), or the arena's diagonal."""
        w, h = self.arena.width_m, self.arena.height_m
        if self.fitness_distance == "diagonal" or len(sources) == 0:
            return float(math.hypot(w, h))
        corners = ((0.0, 0.0), (w, 0.0), (0.0, h), (w, h))
        return max(math.hypot(cx - float(sx), cy - float(sy))
                   for sx, sy in sources for cx, cy in corners)


def _check_inside(field: str, rect: Rect, width: float, height: float) -> None:
    if rect.x_min < 0 or rect.y_min < 0 or rect.x_max > width or rect.y_max > height:
        raise ValueError(
            f"{field} = [{rect.x_min}, {rect.x_max}] x [{rect.y_min}, {rect.y_max}] m "
            f"must lie inside the arena [0, {width}] x [0, {height}] m"
        )
