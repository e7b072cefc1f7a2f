"""docker-compose.yml against the real CLI: there is no Docker engine here to run it.

Every `plumeforge` command in the file is parsed (not run) by the same
application the console script runs (`plumeforge.cli.build_app`), so a
renamed or removed option, or a value out of its range, fails here instead
of in a container.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import typer
import yaml

from plumeforge.cli import build_app

ROOT = Path(__file__).resolve().parents[2]
COMPOSE = ROOT / "docker-compose.yml"
CLI = typer.core.TyperGroup


@pytest.fixture(scope="module")
def compose() -> dict[str, Any]:
    data = yaml.safe_load(COMPOSE.read_text())
    assert isinstance(data, dict)
    return data


@pytest.fixture(scope="module")
def cli() -> CLI:
    """Every command exactly as `plumeforge` registers them."""
    group = typer.main.get_command(build_app())
    assert isinstance(group, CLI)
    return group


def parse(group: CLI, args: list[str]) -> tuple[str, dict[str, Any]]:
    """Parse `plumeforge ARGS` without running it: (command name, its parameter values).

    Raises what the CLI raises on that command line: a usage error (exit code 2).
    """
    with group.make_context("plumeforge", list(args)) as ctx:
        name, command, rest = group.resolve_command(ctx, list(args))
        assert name is not None and command is not None
        with command.make_context(name, rest, parent=ctx) as sub:
            return name, dict(sub.params)


def command_of(service: dict[str, Any]) -> list[str]:
    command = service["command"]
    assert isinstance(command, list), "exec form only: no shell between tini and plumeforge"
    return [str(part) for part in command]


def test_two_services_from_the_one_image(compose: dict[str, Any]) -> None:
    services = compose["services"]
    assert set(services) == {"coordinator", "worker"}
    for service in services.values():
        assert service["build"]["dockerfile"] == "deploy/Dockerfile"
        assert (ROOT / service["build"]["context"] / service["build"]["dockerfile"]).is_file()
        assert service["image"] == "plumeforge:latest"
    dockerfile = (ROOT / "deploy" / "Dockerfile").read_text()
    assert 'ENTRYPOINT ["plumeforge"]' in dockerfile  # so `command` holds plumeforge's arguments


def test_coordinator_publishes_zenoh_and_api_ports(compose: dict[str, Any], cli: CLI) -> None:
    coordinator = compose["services"]["coordinator"]
    # "[HOST-IP:]HOST-PORT:CONTAINER-PORT" -> {container port: host port}
    published = {p.split(":")[-1]: p.split(":")[-2] for p in map(str, coordinator["ports"])}
    assert published == {"7447": "7447", "8000": "8000"}
    name, params = parse(cli, command_of(coordinator))
    assert name == "up"
    assert params["workers"] == 0
    assert params["zenoh_endpoint"] == "tcp/0.0.0.0:7447"  # all container interfaces
    assert params["router"] is None


def test_database_lives_on_a_named_volume(compose: dict[str, Any], cli: CLI) -> None:
    coordinator = compose["services"]["coordinator"]
    _, params = parse(cli, command_of(coordinator))
    mounts = dict(str(v).split(":", 1) for v in coordinator["volumes"])
    volume = next(name for name, target in mounts.items() if target == "/data")
    assert volume in compose["volumes"]  # named, so it outlives `docker compose down`
    assert Path(params["db"]).parent == Path("/data")


def test_workers_connect_to_the_coordinator_and_scale(compose: dict[str, Any], cli: CLI) -> None:
    worker = compose["services"]["worker"]
    name, params = parse(cli, command_of(worker))
    assert name == "worker"
    assert params["connect"] == "tcp/coordinator:7447"
    assert params["processes"] == 1
    assert worker["depends_on"] == ["coordinator"]
    # `--scale worker=8` needs replicas that do not clash: no fixed name, no host ports.
    assert "container_name" not in worker
    assert "ports" not in worker


@pytest.mark.parametrize("args", [
    ["up", "--workers", "0", "--zenoh-endpoint", "tcp/0.0.0.0:7447"],  # a renamed flag
    ["worker", "--connect", "tcp/coordinator:7447", "--processes", "0"],  # out of range
    ["workers", "--connect", "tcp/coordinator:7447"],  # a renamed command
])
def test_a_command_the_cli_does_not_take_is_caught(cli: CLI, args: list[str]) -> None:
    with pytest.raises(typer.TyperException) as err:
        parse(cli, args)
    assert getattr(err.value, "exit_code", None) == 2  # a usage error, as on the command line


def test_console_script_runs_each_compose_command(compose: dict[str, Any]) -> None:
    """The installed `plumeforge` (the image's entry point) knows every command used."""
    script = Path(sys.executable).with_name("plumeforge")
    for service in compose["services"].values():
        name = command_of(service)[0]
        done = subprocess.run([str(script), name, "--help"], capture_output=True, text=True,
                              timeout=60)
        assert done.returncode == 0, done.stderr
