"""Shared test helpers, and the numba cache warmed before the first test."""

from __future__ import annotations

import os
import subprocess
import sys
from typing import Any

import pytest

from common.config import EnvironmentConfig, load_environment, with_overrides


def pytest_sessionstart(session: pytest.Session) -> None:
    """Compile the kernels once (tests/warm_kernels.py) on the main process, before xdist
    starts its workers and the tests their stacks; about 1 s when the cache is warm."""
    if hasattr(session.config, "workerinput") or os.environ.get("PLUMEFORGE_WARM") == "0":
        return
    subprocess.run([sys.executable, "-m", "tests.warm_kernels"], check=True, timeout=900,
                   stdout=subprocess.DEVNULL)


def environment(name: str = "stable", **overrides: Any) -> EnvironmentConfig:
    """A bundled environment with dotted-path overrides, validated again.

    ``environment("stable", **{"wind.turbulence_std_mps": 0.0})``
    """
    return with_overrides(load_environment(name), overrides)
