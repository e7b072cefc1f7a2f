"""Every command's help: no Python types, fixed sets of values listed and checked, the
bundled configs named; and `validate`, which takes a controller or a run id."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any, get_args

import pytest
import typer
from typer.testing import CliRunner

from plumeforge.cli import build_app

APP = build_app()
CLI = CliRunner(env={"COLUMNS": "200"})  # wide: rich wraps no name in two


def _paths(command: Any, path: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out = [path]
    for name, sub in getattr(command, "commands", {}).items():
        out += _paths(sub, (*path, name))
    return out


COMMANDS = _paths(typer.main.get_command(APP))


def test_the_tree_is_every_command() -> None:
    assert len(COMMANDS) > 30 and ("campaign", "run") in COMMANDS
    assert ("bench", "service") in COMMANDS and ("validate-controller",) in COMMANDS


@pytest.mark.parametrize("path", COMMANDS, ids=lambda p: " ".join(p) or "plumeforge")
def test_help_shows_no_python_types(path: tuple[str, ...]) -> None:
    result = CLI.invoke(APP, [*path, "--help"])
    assert result.exit_code == 0, result.output
    assert "Usage: plumeforge" in result.output and "--help" in result.output
    for python in ("<bool>", "<list[", "<int", "<str>", "<float", "<path>", "{"):
        assert python not in result.output, (python, result.output)


def test_simulate_help_names_the_bundled_configs() -> None:
    from common.config import bundled_files, environment_names

    text = CLI.invoke(APP, ["simulate", "--help"]).output
    assert "Usage: plumeforge simulate [OPTIONS] CONTROLLER" in text
    assert len(environment_names()) == 4
    for name in (*environment_names(), *(p.stem for p in bundled_files("controllers", ".txt")),
                 *(p.stem for p in bundled_files("infotaxis", ".json"))):
        assert name in text, name
    assert "corner, border, scattered" in text  # the start regions
    # a fixed set of values is shown and checked: in the type column when short...
    gp = CLI.invoke(APP, ["gp-benchmark", "--help"]).output
    assert "[sgp|g1|gr|gh]" in gp
    # ...in the help when it is too long for the column
    assert "santa_fe, los_altos, koza1, koza3, paige1, keijzer12" in gp
    evolve = CLI.invoke(APP, ["evolve", "--help"]).output
    assert all(p.stem in evolve for p in bundled_files("experiments"))


@pytest.mark.parametrize(("args", "option", "allowed"), [
    (["gp-benchmark", "--algorithm", "g9"], "--algorithm", ["sgp", "g1", "gr", "gh"]),
    (["runs", "--status", "done"], "--status", ["queued", "finished", "failed", "cancelled"]),
    (["up", "--log-level", "loud"], "--log-level", ["debug", "warning"]),
    (["plume", "--env", "nowhere"], "--env", ["stable", "meandering", "wind_tunnel"]),
    (["validate", "random_walk", "--start", "middle"], "--start", ["corner", "border"]),
])
def test_a_bad_value_exits_2_naming_the_option_and_what_is_allowed(
        args: list[str], option: str, allowed: list[str]) -> None:
    result = CLI.invoke(APP, args)
    assert result.exit_code == 2, result.output
    assert f"Invalid value for '{option}'" in result.output or \
        f"Invalid value for {option}" in result.output
    assert all(a in result.output for a in allowed), result.output


def test_the_cli_copies_of_library_choices_agree() -> None:
    from common.gp import Algorithm
    from common.gp.benchmarks import PROBLEMS
    from plumeforge.cli import _client, _gp_commands
    from services.store import RunStatus

    assert get_args(_client.RunStatus) == get_args(RunStatus)
    assert get_args(_gp_commands.Algorithm) == get_args(Algorithm)
    assert get_args(_gp_commands.Problem) == PROBLEMS


def test_building_the_cli_reads_no_config() -> None:
    """The bundled names are read when a help shows them, not on every invocation."""
    code = ("import sys, typer; from plumeforge.cli import build_app; "
            "typer.main.get_command(build_app()); print('common.config' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_validate_takes_a_controller_and_its_old_spelling_still_works() -> None:
    args = ["random_walk", "--env", "stable", "--instances", "2", "--json"]
    new = CLI.invoke(APP, ["validate", *args])
    old = CLI.invoke(APP, ["validate-controller", *args])
    assert new.exit_code == 0 and old.exit_code == 0, new.output + old.output
    assert json.loads(new.stdout.splitlines()[-1]) == json.loads(old.stdout.splitlines()[-1])
    assert json.loads(new.stdout.splitlines()[-1])["instances"] == 2
    assert new.stderr == ""
    assert old.stderr.strip().splitlines() == [
        "`plumeforge validate-controller` is now `plumeforge validate`; it takes a controller "
        "or a run id"]
    assert "validate-controller" not in CLI.invoke(APP, ["--help"]).output  # hidden


def test_validate_tells_a_run_id_from_a_controller(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    nobody = "http://127.0.0.1:9"
    run = CLI.invoke(APP, ["validate", "0123456789ab", "--url", nobody])
    assert run.exit_code == 1 and f"cannot reach {nobody}" in run.stderr  # asked the server
    mixed = CLI.invoke(APP, ["validate", "0123456789ab", "--env", "stable"])
    assert mixed.exit_code == 2 and "Invalid value for --env" in mixed.output
    assert "is a run id" in mixed.output
    here = CLI.invoke(APP, ["validate", "random_walk", "--url", nobody])
    assert here.exit_code == 2 and "'random_walk' is a controller" in here.output
    neither = CLI.invoke(APP, ["validate", "nothing_here"])
    assert neither.exit_code == 2 and "no run id (12 hex digits)" in neither.output
    assert "random_walk" in neither.output  # the bundled controllers
    monkeypatch.chdir(tmp_path)
    (tmp_path / "0123456789ab").write_text("moveUpwind(d = 0.5)\n")
    both = CLI.invoke(APP, ["validate", "0123456789ab"])
    assert both.exit_code == 2 and "write ./0123456789ab for the file" in both.output
    as_run = CLI.invoke(APP, ["validate", "0123456789ab", "--url", nobody])
    assert as_run.exit_code == 1 and "cannot reach" in as_run.stderr
