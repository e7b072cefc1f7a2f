"""Shared test helpers."""

from __future__ import annotations

from typing import Any

from common.config import EnvironmentConfig, load_environment, parse_environment


def environment(name: str = "stable", **overrides: Any) -> EnvironmentConfig:
    """A bundled environment with dotted-path overrides, validated again.

    ``environment("stable", **{"wind.turbulence_std_mps": 0.0})``
    """
    data = load_environment(name).model_dump()
    for path, value in overrides.items():
        node = data
        *parents, leaf = path.split(".")
        for key in parents:
            node = node[int(key)] if isinstance(node, list) else node[key]
        node[leaf] = value
    return parse_environment(data, f"{name}+overrides")
