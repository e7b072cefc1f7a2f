"""The import contracts of pyproject.toml: kept by the project, broken by a wrong import.

`lint-imports` runs on a copy of the four packages with the project's own
configuration, once as they are and once with one deliberately wrong import
added, so the contracts are shown to catch what they claim to.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("common", "services", "workers", "plumeforge")


def lint(tree: Path) -> subprocess.CompletedProcess[str]:
    script = Path(sys.executable).with_name("lint-imports")
    env = {**os.environ, "PYTHONPATH": f"{tree}{os.pathsep}{ROOT}", "COLUMNS": "400"}
    return subprocess.run([str(script), "--config", str(tree / "pyproject.toml")], cwd=tree,
                          env=env, capture_output=True, text=True, timeout=120)


@pytest.fixture
def tree(tmp_path: Path) -> Path:
    for name in PACKAGES:
        shutil.copytree(ROOT / name, tmp_path / name,
                        ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    return tmp_path


def test_the_project_keeps_every_contract(tree: Path) -> None:
    done = lint(tree)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "2 kept, 0 broken" in done.stdout


@pytest.mark.parametrize(("module", "line", "broken"), [
    ("services/api/_app.py", "import workers", "layers"),  # services never import workers
    ("workers/_worker.py", "import services.store", "layers"),
    ("common/sim/_wind.py", "import services", "layers"),  # common imports nothing above it
    ("services/store/_open.py", "import plumeforge.cli", "layers"),
    ("services/api/_app.py", "from common.sim._wind import grid_shape", "private"),
    ("common/evolution/_methods.py", "from common.controllers._kernel import F_COLUMNS",
     "private"),
])
def test_a_wrong_import_breaks_a_contract(tree: Path, module: str, line: str,
                                          broken: str) -> None:
    path = tree / module
    path.write_text(path.read_text() + f"\n{line}  # noqa\n")
    done = lint(tree)
    assert done.returncode == 1, done.stdout
    assert "1 kept, 1 broken" in done.stdout, done.stdout
    importer = module.removesuffix(".py").replace("/", ".")
    assert importer in done.stdout  # the report names the module that imports
    contract = ("layers: plumeforge" if broken == "layers"
                else "no package imports another's _private modules")
    assert f"{contract}" in done.stdout.split("Broken contracts")[-1]
