"""Debian's chromium for the browser tests (dashboard, campaign reports), via playwright."""

from __future__ import annotations

import os
import shutil

import pytest

__all__ = ["CHROMIUM_ARGS", "chromium_path"]

# what this machine kind needs for a headless Chromium on a closed network
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--disable-dev-shm-usage"]


def chromium_path() -> str:
    path = os.environ.get("PLUMEFORGE_CHROMIUM") or shutil.which("chromium") or ""
    if not path:
        pytest.fail("Debian's chromium is not installed: `make test` installs it "
                    "(apt-get install chromium), or set PLUMEFORGE_CHROMIUM to a Chromium binary")
    return path
