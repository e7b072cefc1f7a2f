"""deploy/Dockerfile without a Docker engine: what it copies exists, its steps run here.

The two RUN steps that are plumeforge's own (reading the pinned dependencies
out of pyproject.toml, warming numba's cache) are executed as written.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCKERFILE = ROOT / "deploy" / "Dockerfile"


def instructions() -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) with line continuations joined and comments dropped."""
    text = re.sub(r"\\\n(\s*#.*\n)*", " ", DOCKERFILE.read_text())
    out = []
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            keyword, _, rest = line.partition(" ")
            out.append((keyword.upper(), rest.strip()))
    return out


def test_base_image_entry_point_and_user() -> None:
    steps = instructions()
    assert steps[0] == ("FROM", "python:3.11-slim")
    assert ("ENTRYPOINT", '["plumeforge"]') in steps
    users = [i for i, (k, _) in enumerate(steps) if k == "USER"]
    assert users and steps[users[-1]][1] not in ("root", "0")  # runs unprivileged
    warm = next(i for i, (k, v) in enumerate(steps) if k == "RUN" and "warm_cache.py" in v)
    assert warm > users[-1]  # the cache is written by, and so writable for, that user
    env = " ".join(v for k, v in steps if k == "ENV")
    assert re.search(r"XDG_CACHE_HOME=/opt/\S+", env)


def test_every_copied_path_is_in_the_build_context() -> None:
    sources = [src for k, v in instructions() if k == "COPY" for src in shlex.split(v)[:-1]]
    found = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    packages = {name.rstrip("*") for name in found["packages"]["find"]["include"]}
    assert packages == {"common", "services", "workers", "plumeforge"}
    assert {"pyproject.toml", "configs"} | packages <= set(sources)  # every package ships
    for src in sources:
        assert (ROOT / src).exists(), src
    ignored = (ROOT / "deploy" / "Dockerfile.dockerignore").read_text().split()
    assert "**/.venv" in ignored and "**/*.db" in ignored


def test_dependency_step_installs_exactly_the_pinned_dependencies(tmp_path: Path) -> None:
    (run,) = [v for k, v in instructions() if k == "RUN" and "tomllib" in v]
    script = re.search(r'python -c "(.+?)"', run)
    assert script is not None
    (tmp_path / "pyproject.toml").write_bytes((ROOT / "pyproject.toml").read_bytes())
    done = subprocess.run([sys.executable, "-c", script.group(1)], cwd=tmp_path,
                          capture_output=True, text=True, check=True, timeout=60)
    wanted = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    assert done.stdout.split() == wanted
    assert all("==" in line for line in wanted)  # "with the pinned deps"


def test_warm_cache_fills_the_numba_cache_under_xdg_cache_home(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The script compiles into the folder plumeforge names under XDG_CACHE_HOME (the one
    a worker reads at start). The folder starts as a copy of the suite's warm cache less
    the plume generator's kernel, so the script has exactly that kernel to compile and
    write (from an empty cache, the same run compiles everything: about a minute)."""
    import common

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    target = Path(common._numba_cache_dir())  # the folder a process with this XDG uses
    shutil.copytree(os.environ["NUMBA_CACHE_DIR"], target)
    generator = [p for p in target.rglob("_generate._generate-*") if p.is_file()]
    assert generator  # its index and machine code, now removed
    for path in generator:
        path.unlink()
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    done = subprocess.run([sys.executable, str(ROOT / "deploy" / "warm_cache.py")], env=env,
                          cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    (cache,) = (tmp_path / "plumeforge" / "numba").iterdir()  # one folder: this source hash
    assert cache == target and str(cache) in done.stdout
    written = {p.name for p in cache.rglob("_generate._generate-*")}
    assert any(n.endswith(".nbi") for n in written) and any(n.endswith(".nbc")
                                                            for n in written)
