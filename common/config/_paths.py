"""Where bundled configs are, and the error every config problem raises.

Imported by the config models (an experiment's `params_file` names a bundled
file) and by the YAML loaders alike; it imports neither.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["ConfigError", "bundled_files", "configs_dir"]


class ConfigError(ValueError):
    """A config file or mapping that does not validate; the message names every bad field."""


def configs_dir(kind: str) -> Path:
    """A folder of bundled configs: ``$PLUMEFORGE_CONFIGS/<kind>``, else ``configs/<kind>``
    at the project root (a source checkout or an editable install)."""
    env = os.environ.get("PLUMEFORGE_CONFIGS")
    if env and (Path(env) / kind).is_dir():
        return Path(env) / kind
    here = Path(__file__).resolve()
    for parent in here.parents:
        candidate = parent / "configs" / kind
        if candidate.is_dir():
            return candidate
    raise ConfigError(f"configs/{kind} not found next to the installed package")


def bundled_files(kind: str, suffix: str = ".yaml") -> list[Path]:
    """The bundled configs of `kind` (files of configs/<kind> ending in `suffix`), by name."""
    return sorted(configs_dir(kind).glob(f"*{suffix}"))
