"""deploy/systemd/plumeforge-worker.service against systemd and the real CLI.

Nothing here runs under systemd (no init system on the development machines):
`systemd-analyze verify` parses the unit, where installed, and its ExecStart,
with the example environment file's values, is parsed by the same
application the console script runs.
"""

from __future__ import annotations

import configparser
import inspect
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import typer

from plumeforge.cli import build_app
from services.coordinator import Coordinator

SYSTEMD = Path(__file__).resolve().parents[2] / "deploy" / "systemd"
UNIT = SYSTEMD / "plumeforge-worker.service"
ENV_FILE = SYSTEMD / "worker.env.example"


def unit() -> configparser.ConfigParser:
    parser = configparser.ConfigParser(interpolation=None, strict=True)
    parser.optionxform = str  # type: ignore[assignment,method-assign]  # keys are case-sensitive
    parser.read_string(UNIT.read_text())
    return parser


def env_file() -> dict[str, str]:
    lines = [line for line in ENV_FILE.read_text().splitlines()
             if line.strip() and not line.startswith("#")]
    return dict(line.split("=", 1) for line in lines)


def test_unit_has_the_documented_settings() -> None:
    service = unit()["Service"]
    assert service["User"] == service["Group"] == "plumeforge"  # a dedicated user
    assert service["Restart"] == "on-failure" and service["KillSignal"] == "SIGTERM"
    assert int(service["Nice"]) == 10
    # a drain finishes the job in hand; a job is handed out again after its lease anyway
    lease_s = inspect.signature(Coordinator).parameters["lease_s"].default
    assert lease_s < int(service["TimeoutStopSec"]) <= 2 * lease_s
    assert service["EnvironmentFile"] == "/etc/plumeforge/worker.env"
    assert unit()["Install"]["WantedBy"] == "multi-user.target"


def test_exec_start_is_a_worker_command_line(monkeypatch: pytest.MonkeyPatch) -> None:
    """ExecStart with the example env file: `plumeforge worker` parses it, --processes auto,
    and the Zenoh file comes from PLUMEFORGE_ZENOH_CONFIG (not on the command line)."""
    env = env_file()
    assert set(env) == {"PLUMEFORGE_CONNECT", "PLUMEFORGE_ZENOH_CONFIG"}
    argv = shlex.split(unit()["Service"]["ExecStart"])
    assert argv[0].endswith("/bin/plumeforge") and argv[1] == "worker"
    args = [env[a[2:-1]] if a.startswith("${") else a for a in argv[2:]]
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    group = typer.main.get_command(build_app())
    assert isinstance(group, typer.core.TyperGroup)
    command = group.get_command(typer.Context(group), "worker")
    assert command is not None
    with command.make_context("worker", list(args)) as ctx:  # click consumes the list
        params = dict(ctx.params)
    assert params["connect"] == env["PLUMEFORGE_CONNECT"]
    assert args[args.index("--processes") + 1] == "auto"
    assert 1 <= params["processes"] <= len(os.sched_getaffinity(0))  # what auto made of it
    assert params["zenoh_config"] == env["PLUMEFORGE_ZENOH_CONFIG"]


def test_exec_start_options_are_in_worker_help() -> None:
    help_text = subprocess.run([sys.executable, "-m", "plumeforge", "worker", "--help"],
                               check=True, capture_output=True, text=True, timeout=60,
                               env={"COLUMNS": "200", "NO_COLOR": "1", "PATH": ""}).stdout
    options = [a for a in shlex.split(unit()["Service"]["ExecStart"]) if a.startswith("--")]
    assert options == ["--connect", "--processes"]
    for option in [*options, "--zenoh-config"]:
        assert option in help_text, option
    assert "PLUMEFORGE_ZENOH_CONFIG" in help_text


def test_systemd_analyze_verify_accepts_the_unit(tmp_path: Path) -> None:
    """systemd's own parser: an unknown key or a value out of range is reported on stderr
    (exit code 0 all the same), a missing executable fails. ExecStart points at this
    checkout's console script, since /opt/plumeforge does not exist here."""
    if shutil.which("systemd-analyze") is None:
        pytest.skip("systemd-analyze is not installed")
    script = Path(sys.executable).with_name("plumeforge")
    assert script.exists()
    local = tmp_path / UNIT.name
    local.write_text(UNIT.read_text().replace("/opt/plumeforge/.venv/bin/plumeforge",
                                              str(script)))
    assert str(script) in local.read_text()
    verify = subprocess.run(["systemd-analyze", "verify", str(local)], capture_output=True,
                            text=True, timeout=60)
    assert verify.returncode == 0 and verify.stderr == "", verify.stderr
    typo = tmp_path / "typo.service"  # the check does bite
    typo.write_text(local.read_text().replace("Nice=10", "Nicee=10"))
    typo_verify = subprocess.run(["systemd-analyze", "verify", str(typo)],
                                 capture_output=True, text=True, timeout=60)
    assert "Unknown key" in typo_verify.stderr
