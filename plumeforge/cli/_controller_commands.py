"""Controller commands: simulate, validate (a controller here or a run's best on its
server; `validate-controller` is its old spelling), fidelity, evolve, bench eval."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from plumeforge.cli._client import DEFAULT_URL, validate_run
from plumeforge.cli._output import FIGURE_HELP, print_figures

if TYPE_CHECKING:
    from common.controllers import Scenario
    from common.gp import Genome, PrimitiveSet

ControllerArg = Annotated[str, typer.Argument(
    help="a bundled controller ({controllers}) or a controller file")]
EnvOpt = Annotated[str, typer.Option(
    "--env", help="environment: {environments}, or a YAML file")]
StartOpt = Annotated[str, typer.Option(
    "--start", help="start region of the environment: {starts}")]
InfotaxisOpt = Annotated[str | None, typer.Option(
    "--infotaxis", help="Infotaxis parameters for a controller's Infotaxis() nodes: a bundled "
    "file ({infotaxis}) or a path", show_default="ei_ENV_START, the scenario's EI "
    "parameters, as the thesis's GPInfotaxis (Table 4.15)")]
RobotsOpt = Annotated[int, typer.Option("--robots", min=1, max=64, help="robots in the team")]
JsonOpt = Annotated[bool, typer.Option("--json", help="end with one JSON line")]
# a run id: what the coordinator gives a run (services.coordinator: uuid4().hex[:12])
_RUN_ID = re.compile(r"[0-9a-f]{12}")
_HERE = "Controller (validated here)"
_SERVER = "Run (validated by the server that ran it)"


def _controller(name: str) -> tuple[PrimitiveSet, Genome]:
    from common.controllers import ControllerSyntaxError, load_named_controller
    from common.gp import GenomeError

    try:
        return load_named_controller(name)
    except (ControllerSyntaxError, GenomeError, FileNotFoundError, ValueError) as err:
        raise typer.BadParameter(str(err), param_hint="CONTROLLER") from None


def _scenario(env: str, start: str, robots: int, fitness: str = "F2") -> Scenario:
    from common.config import ConfigError, load_environment
    from common.controllers import Scenario

    try:
        environment = load_environment(env)
    except ConfigError as err:
        raise typer.BadParameter(str(err), param_hint="--env") from None
    try:
        return Scenario(environment, start, robots, fitness)  # type: ignore[arg-type]
    except ValueError as err:
        raise typer.BadParameter(str(err), param_hint="--start") from None


def _compiled(pset: PrimitiveSet, genome: Genome, env: str, start: str,
              infotaxis: str | None = None) -> Any:
    """The controller compiled; a tree with Infotaxis() nodes gets the parameters of
    `infotaxis` (default: the scenario's EI file), with GPI's model settings."""
    from common.config import ConfigError, parse_experiment
    from common.controllers import ControllerCompileError, compile_controller
    from common.evolution import plume_model_of

    model = None
    if "Infotaxis" in {pset.symbols[int(s)].name for s in genome.sym}:
        params = infotaxis or f"ei_{Path(env).stem}_{start}"
        try:
            model = plume_model_of(parse_experiment(
                {"name": "controller", "method": "gpi", "environment": env, "start": start,
                 "infotaxis": {"params_file": params}}, f"--infotaxis {params}"))
        except (ConfigError, ValueError) as err:
            raise typer.BadParameter(str(err), param_hint="--infotaxis") from None
    try:
        return compile_controller(pset, genome, model)
    except ControllerCompileError as err:
        raise typer.BadParameter(str(err), param_hint="CONTROLLER") from None


def simulate(
    controller: ControllerArg,
    env: EnvOpt = "stable",
    start: StartOpt = "corner",
    robots: RobotsOpt = 1,
    seed: Annotated[int, typer.Option("--seed", min=0, help="instance seed")] = 1,
    evaluation: Annotated[int, typer.Option("--evaluation", min=1,
                                            help="evaluation number (odd: lower corner)")] = 1,
    out: Annotated[Path, typer.Option("--out", help=FIGURE_HELP)] = Path("run.png"),
    infotaxis: InfotaxisOpt = None,
) -> None:
    """Run a controller once and draw its trajectories over the plume."""
    from common.controllers import run_episode
    from common.sim import episode_start, generate_instance, plume_maps
    from common.viz import plot_plume

    pset, genome = _controller(controller)
    scenario = _scenario(env, start, robots)
    ctl = _compiled(pset, genome, env, start, infotaxis)
    config = scenario.environment
    inst = generate_instance(config, seed)
    poses, episode_seed = episode_start(config, start, evaluation - 1, robots,
                                        (seed, evaluation), inst.world)
    res = run_episode(ctl, inst, poses, episode_seed, record=True)
    for r in range(robots):
        step = int(res.success_step[r])
        outcome = (f"reached the source at t = {step * config.dt_s:.1f} s" if step >= 0
                   else f"did not reach it; {res.final_distance_m[r]:.2f} m away at the end")
        typer.echo(f"robot {r + 1}: {outcome}")
    typer.echo(f"team: {'success' if res.success_any else 'failure'} (any robot), "
               f"{'success' if res.success_all else 'failure'} (all robots)")
    assert res.trajectory is not None
    found = [int(s) for s in res.success_step if s >= 0]
    verdict = (f"found at t = {min(found) * config.dt_s:.1f} s" if found
               else "not found in time")
    path = plot_plume(config, seed, plume_maps(inst.tape, inst.world), inst.tape.sources, out,
                      [res.trajectory], title=f"{Path(controller).stem} on {config.name}/{start},"
                      f" {robots} robot(s), instance {seed}: source {verdict}")
    typer.echo(f"wrote {path}")


def _validate_here(controller: str, env: str, start: str, robots: int, instances: int,
                   as_json: bool, infotaxis: str | None) -> None:
    from common.controllers import validate

    pset, genome = _controller(controller)
    scenario = _scenario(env, start, robots)
    result = validate(_compiled(pset, genome, env, start, infotaxis), scenario, instances)
    summary = result.summary()
    typer.echo(f"{Path(controller).stem} on {scenario.environment.name}/{start}, "
               f"{robots} robot(s), {instances} instances")
    typer.echo(f"success rate        {summary['success_rate']:.1%}")
    if result.durations_s:
        typer.echo(f"durations (s)       median {summary['median_duration_s']:.1f}, "
                   f"mean {summary['mean_duration_s']:.1f}, "
                   f"min {min(result.durations_s):.1f}, max {max(result.durations_s):.1f}")
    typer.echo(f"diversity (m)       {summary['diversity_m']:.1f}  (behavioural: the mean "
               "Euclidean distance between two searches' paths, each a vector of positions)")
    if as_json:
        typer.echo(json.dumps({**summary, "durations_s": result.durations_s}))


def _is_controller(target: str) -> bool:
    from plumeforge.cli._help import bundled_names

    return Path(target).is_file() or target in bundled_names("controllers").split(", ")


def _given(ctx: typer.Context, names: dict[str, str]) -> list[str]:
    """The options of `names` (parameter: option) given on the command line."""
    return [opt for name, opt in names.items()
            if getattr(ctx.get_parameter_source(name), "name", "") == "COMMANDLINE"]


def validate_command(
    ctx: typer.Context,
    target: Annotated[str, typer.Argument(
        metavar="CONTROLLER|RUN", help="a bundled controller ({controllers}) or a controller "
        "file, validated here; or a run id (12 hex digits, `plumeforge runs` lists them), "
        "whose best the server validates in the run's scenario")],
    env: Annotated[str, typer.Option("--env", rich_help_panel=_HERE,
                                     help="environment: {environments}, or a YAML file")]
    = "stable",
    start: Annotated[str, typer.Option("--start", rich_help_panel=_HERE,
                                       help="start region of the environment: {starts}")]
    = "corner",
    robots: Annotated[int, typer.Option("--robots", min=1, max=64, rich_help_panel=_HERE,
                                        help="robots in the team")] = 1,
    infotaxis: Annotated[str | None, typer.Option(
        "--infotaxis", rich_help_panel=_HERE, help="Infotaxis parameters for a controller's "
        "Infotaxis() nodes: a bundled file ({infotaxis}) or a path",
        show_default="ei_ENV_START, the scenario's EI parameters")] = None,
    url: Annotated[str, typer.Option("--url", envvar="PLUMEFORGE_URL", rich_help_panel=_SERVER,
                                     help="the API of a `plumeforge up`")] = DEFAULT_URL,
    token: Annotated[str | None, typer.Option(
        "--token", envvar="PLUMEFORGE_API_TOKEN", rich_help_panel=_SERVER,
        help="Bearer token for changes")] = None,
    instances: Annotated[int, typer.Option("--instances", min=1, max=10_000,
                                           help="validation instances (a server takes at "
                                           "most 1000)")] = 30,
    as_json: JsonOpt = False,
) -> None:
    """Validate a controller here, or a run's best on its server: success rate, durations,
    diversity (thesis 4.2.1).

    A file or a bundled name is a controller, 12 hex digits a run (--url: the run, if both).
    """
    here = {"env": "--env", "start": "--start", "robots": "--robots",
            "infotaxis": "--infotaxis"}
    server = {"url": "--url", "token": "--token"}
    is_controller, is_run = _is_controller(target), bool(_RUN_ID.fullmatch(target))
    if is_controller and is_run:
        if not _given(ctx, server):
            raise typer.BadParameter(
                f"{target!r} is both a file here and a run id: write ./{target} for the "
                "file, or give --url for the run", param_hint="CONTROLLER|RUN")
        is_controller = False
    if is_controller:
        if given := _given(ctx, server):
            raise typer.BadParameter(f"{target!r} is a controller, validated here; "
                                     f"{given[0]} is for a run id", param_hint=given[0])
        _validate_here(target, env, start, robots, instances, as_json, infotaxis)
    elif is_run:
        if given := _given(ctx, here):
            raise typer.BadParameter(f"{target!r} is a run id: the server validates its best "
                                     f"in the run's own scenario; {given[0]} is for a "
                                     "controller", param_hint=given[0])
        validate_run(url, token, target, instances, as_json)
    else:
        from plumeforge.cli._help import bundled_names

        raise typer.BadParameter(
            f"{target!r} is no controller file, no bundled controller "
            f"({bundled_names('controllers')}) and no run id (12 hex digits)",
            param_hint="CONTROLLER|RUN")


def validate_controller(
    controller: ControllerArg,
    env: EnvOpt = "stable",
    start: StartOpt = "corner",
    robots: RobotsOpt = 1,
    instances: Annotated[int, typer.Option("--instances", min=1, max=10_000)] = 30,
    as_json: JsonOpt = False,
    infotaxis: InfotaxisOpt = None,
) -> None:
    """The old spelling of `validate CONTROLLER` (hidden; says so, then validates)."""
    typer.echo("`plumeforge validate-controller` is now `plumeforge validate`; it takes a "
               "controller or a run id", err=True)
    _validate_here(controller, env, start, robots, instances, as_json, infotaxis)


def evolve(
    experiment: Annotated[str, typer.Argument(
        help="a bundled experiment ({experiments}; `plumeforge experiments` describes them) "
        "or a YAML file")],
    local: Annotated[bool, typer.Option("--local", help="run here: the service's run loop "
                                        "with in-process workers (required; `submit` sends "
                                        "the experiment to a service)")] = False,
    processes: Annotated[int, typer.Option("--processes", min=0, max=1024,
                                           help="local workers (0: one per core)")] = 0,
    as_json: JsonOpt = False,
    save: Annotated[Path | None, typer.Option("--save", help="write the best: a controller "
                                              "file (GP, GPI) or parameters JSON (EI, IDB)")]
    = None,
) -> None:
    """Evolve an experiment here, in this process, and validate the best (`submit` sends
    it to a running `plumeforge up` instead).

    Any method (GP, GPI, EI, IDB); docs/experiments.md: how long each bundled one takes.
    """
    from plumeforge.cli._evolve_local import run_local

    if not local:
        raise typer.BadParameter("`evolve` runs here: give --local (`plumeforge submit "
                                 "EXPERIMENT` sends it to a running `plumeforge up`)",
                                 param_hint="--local")
    run_local(experiment, processes or None, as_json, save)


def bench_eval_command(
    as_json: JsonOpt = False,
    repeats: Annotated[int, typer.Option("--repeats", min=1, help="timed repeats")] = 5,
    episodes: Annotated[int, typer.Option("--episodes", min=1, help="episodes per repeat")]
    = 200,
) -> None:
    """× real time of thesis Algorithm 6.1 episodes (1 robot; 10 robots on meandering)."""
    from common.benchmarking import bench_eval

    result = bench_eval(repeats=repeats, episodes=episodes)
    print_figures(result, as_json)


def fidelity(
    instances: Annotated[int, typer.Option("--instances", min=1, max=1000,
                                           help="instances per environment and scenario")]
    = 30,
    as_json: JsonOpt = False,
    world: Annotated[list[str] | None, typer.Option(
        "--set", metavar="FIELD=VALUE",
        help="an environment field set in every environment, e.g. "
             "sensor.concentration_scale=1 (the SI reading); repeatable")] = None,
) -> None:
    """How this world compares with the thesis's: plume extent per environment, and the
    validation of the thesis's own controllers in their scenarios (docs/fidelity.md)."""
    import yaml

    from common.benchmarking import PLUME_ENVIRONMENTS, fidelity_report
    from common.config import ConfigError, load_environment, with_overrides

    overrides = {}
    for item in world or []:
        field, sep, value = item.partition("=")
        if not sep or not field:
            raise typer.BadParameter(f"{item!r} is not FIELD=VALUE", param_hint="--set")
        overrides[field.strip()] = yaml.safe_load(value)  # 1.4e-5, null, saturated, 90
    try:  # up front, in every environment the report reads, before any work
        for env in (*PLUME_ENVIRONMENTS, "wind_tunnel"):
            with_overrides(load_environment(env), overrides, "--set")
    except ConfigError as err:
        raise typer.BadParameter(str(err), param_hint="--set") from None
    print_figures(fidelity_report(instances, overrides), as_json)


def register(app: typer.Typer, bench: typer.Typer) -> None:
    """Add this module's commands to the CLI (`bench`: the `plumeforge bench` group)."""
    app.command()(simulate)
    app.command("validate")(validate_command)
    app.command("validate-controller", hidden=True)(validate_controller)
    app.command()(fidelity)
    app.command()(evolve)
    bench.command("eval")(bench_eval_command)
