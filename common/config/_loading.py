"""Loading environment configs from YAML with errors a person can act on."""

from __future__ import annotations

import copy
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from common.config._environment import EnvironmentConfig
from common.config._experiment import ExperimentConfig, resolve_params_file
from common.config._paths import ConfigError, bundled_files, configs_dir
from common.config._sources import LOCAL_CONFIGS, ConfigSource

__all__ = [
    "environment_names",
    "environments_dir",
    "format_validation_error",
    "load_environment",
    "load_experiment",
    "parse_environment",
    "parse_experiment",
    "read_yaml_config",
    "with_overrides",
]


def environments_dir() -> Path:
    """The folder of the bundled environment YAML files (configs/environments)."""
    return configs_dir("environments")


def environment_names() -> list[str]:
    """Names of the bundled environments (file stems)."""
    return [p.stem for p in bundled_files("environments")]


def format_validation_error(err: ValidationError, source: str) -> str:
    """One line per problem: `source: field.path = value: what is allowed`."""
    lines = []
    for e in err.errors():
        path = ".".join(str(p) for p in e["loc"]) or "(top level)"
        value = e.get("input")
        shown = "missing" if e["type"] == "missing" else repr(value)
        if isinstance(value, dict):
            shown = "{...}"
        lines.append(f"{source}: {path} = {shown}: {e['msg']}")
    return "\n".join(lines)


def parse_environment(data: dict[str, Any], source: str = "<config>") -> EnvironmentConfig:
    """Validate a mapping into an EnvironmentConfig or raise ConfigError."""
    try:
        return EnvironmentConfig.model_validate(data)
    except ValidationError as err:
        raise ConfigError(format_validation_error(err, source)) from None


def with_overrides(config: EnvironmentConfig, overrides: Mapping[str, Any],
                   source: str = "overrides") -> EnvironmentConfig:
    """`config` with dotted-path fields replaced and validated again, e.g.
    ``{"sensor.filter_alpha": 1.0, "sources.0.emission_mgps": 0.1}``; ConfigError naming
    a path that is not a field, or a value that is not allowed."""
    data = config.model_dump()
    for path, value in overrides.items():
        node: Any = data
        *parents, leaf = path.split(".")
        try:
            for key in parents:
                node = node[int(key)] if isinstance(node, list) else node[key]
            if isinstance(node, list):
                node[int(leaf)] = value
            elif leaf not in node:
                raise KeyError(leaf)
            else:
                node[leaf] = value
        except (KeyError, IndexError, ValueError, TypeError):
            raise ConfigError(f"{source}: {path!r} is not a field of environment "
                              f"{config.name!r}") from None
    return parse_environment(data, f"{config.name}+{source}")


def read_yaml_config(name_or_path: str | Path, kind: str,
                     configs: ConfigSource = LOCAL_CONFIGS) -> tuple[str, dict[str, Any]]:
    """The mapping in a config of `kind` (a folder of configs/: ``experiments``) that
    `configs` finds: a bundled one by name, a file of its dirs by name, or (when it allows
    paths) a YAML file by path; with how errors name it (its path, or over the API the name
    given, so no error shows where the server keeps it). Its `name` defaults to the file's
    stem."""
    path = configs.find(kind, name_or_path, ".yaml", kind.rstrip("s"))
    shown = str(path) if configs.allow_paths else repr(str(name_or_path))
    try:
        parsed = _parsed(path.resolve(), path.stat().st_mtime_ns)
    except yaml.YAMLError as err:
        raise ConfigError(f"{shown}: not valid YAML{_where(err, configs.allow_paths)}") from None
    except (OSError, UnicodeDecodeError):
        raise ConfigError(f"{shown}: cannot be read as UTF-8 text") from None
    if not isinstance(parsed, dict):
        raise ConfigError(f"{shown}: expected a mapping at the top level")
    data = copy.deepcopy(parsed)
    data.setdefault("name", path.stem)
    return shown, data


def _where(err: yaml.YAMLError, detailed: bool) -> str:
    """Where a YAML file is wrong: yaml's own text (which quotes the lines around it) for a
    local user; only the line, column and problem for a document that came over the API."""
    if detailed:
        return f": {err}"
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None) or "a syntax error"
    return f" (line {mark.line + 1}, column {mark.column + 1}: {problem})" if mark else ""


@lru_cache(maxsize=256)
def _parsed(path: Path, mtime_ns: int) -> Any:
    """A YAML file's content, parsed once per version of the file (its modification time is
    in the key): a run's start, each API check and each verification read the same
    environment, and a parse costs tens of ms."""
    return yaml.safe_load(path.read_text(encoding="utf-8"))


def load_environment(name_or_path: str | Path) -> EnvironmentConfig:
    """Load a bundled environment by name (``stable``) or any YAML file by path."""
    shown, data = read_yaml_config(name_or_path, "environments")
    return parse_environment(data, shown)


def load_experiment(name_or_path: str | Path,
                    configs: ConfigSource = LOCAL_CONFIGS) -> ExperimentConfig:
    """Load an experiment that `configs` finds: a bundled one by name (``quick``), or any
    YAML file by path (LOCAL_CONFIGS); its params_file found the same way."""
    shown, data = read_yaml_config(name_or_path, "experiments", configs)
    return parse_experiment(data, shown, configs)


def parse_experiment(data: Any, source: str = "<experiment>",
                     configs: ConfigSource = LOCAL_CONFIGS) -> ExperimentConfig:
    """An experiment from a mapping (a YAML file's, a client's), its `infotaxis.params_file`
    read first (found by `configs`); ConfigError naming `source` and every bad field."""
    if isinstance(data, dict) and "infotaxis" in data:
        try:
            infotaxis = resolve_params_file(data["infotaxis"], configs)
        except ConfigError as err:
            raise ConfigError(f"{source}: infotaxis.params_file: {err}") from None
        data = {**data, "infotaxis": infotaxis}
    try:
        return ExperimentConfig.model_validate(data)
    except ValidationError as err:
        raise ConfigError(format_validation_error(err, source)) from None
