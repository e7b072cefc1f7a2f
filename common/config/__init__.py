"""Configuration models (pydantic) shared by workers and services."""

from common.config._environment import (
    ArenaConfig,
    CircleObstacle,
    EnvironmentConfig,
    FilamentConfig,
    Rect,
    RectObstacle,
    RobotConfig,
    SensorConfig,
    SourceConfig,
    WindConfig,
)
from common.config._loading import (
    ConfigError,
    environment_names,
    environments_dir,
    format_validation_error,
    load_environment,
    parse_environment,
)

__all__ = [
    "ArenaConfig",
    "CircleObstacle",
    "ConfigError",
    "EnvironmentConfig",
    "FilamentConfig",
    "Rect",
    "RectObstacle",
    "RobotConfig",
    "SensorConfig",
    "SourceConfig",
    "WindConfig",
    "environment_names",
    "environments_dir",
    "format_validation_error",
    "load_environment",
    "parse_environment",
]
