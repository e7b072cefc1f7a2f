"""The simulator commands, run as a user runs them (a real subprocess)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

PLUMEFORGE = [sys.executable, "-m", "plumeforge"]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*PLUMEFORGE, *args], capture_output=True, text=True, timeout=600)


def test_plume_writes_a_png(tmp_path: Path) -> None:
    out = tmp_path / "plume.png"
    proc = run("plume", "--env", "meandering", "--seed", "2", "--out", str(out), "--cell", "1.0")
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000
    assert "meandering seed 2: source at (" in proc.stdout


def test_demo_reports_each_robot(tmp_path: Path) -> None:
    out = tmp_path / "demo.png"
    proc = run("demo", "--robots", "2", "--start", "border", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("evaluation")]
    assert len(lines) == 4 and out.exists()


def test_bench_sim_json_has_the_documented_keys() -> None:
    proc = run("bench", "sim", "--json", "--repeats", "1", "--episodes", "4")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    for key in ("gen_ms", "instance_mb", "stable_x_realtime", "meandering_x_realtime"):
        assert result[key] > 0
    assert result["instance_mb"] < 8


def test_bad_environment_is_a_clear_error() -> None:
    proc = run("plume", "--env", "nowhere")
    assert proc.returncode == 2
    assert "unknown environment 'nowhere'" in proc.stderr
