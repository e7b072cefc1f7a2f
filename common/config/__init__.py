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
from common.config._experiment import (
    INFOTAXIS_PARAMS_FORMAT,
    ExperimentConfig,
    InfotaxisSettings,
    method_names,
    read_infotaxis_params,
    register_method_name,
    resolve_params_file,
)
from common.config._loading import (
    environment_names,
    environments_dir,
    format_validation_error,
    load_environment,
    load_experiment,
    parse_environment,
    parse_experiment,
    with_overrides,
)
from common.config._paths import ConfigError, configs_dir

__all__ = [
    "INFOTAXIS_PARAMS_FORMAT",
    "ArenaConfig",
    "CircleObstacle",
    "ConfigError",
    "EnvironmentConfig",
    "ExperimentConfig",
    "FilamentConfig",
    "InfotaxisSettings",
    "Rect",
    "RectObstacle",
    "RobotConfig",
    "SensorConfig",
    "SourceConfig",
    "WindConfig",
    "configs_dir",
    "environment_names",
    "environments_dir",
    "format_validation_error",
    "load_environment",
    "load_experiment",
    "method_names",
    "parse_environment",
    "parse_experiment",
    "read_infotaxis_params",
    "register_method_name",
    "resolve_params_file",
    "with_overrides",
]
