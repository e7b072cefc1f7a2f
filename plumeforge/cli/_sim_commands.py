"""Simulator commands: plume picture, demo run, simulator benchmark."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from plumeforge.cli._output import FIGURE_HELP, print_figures

EnvOpt = Annotated[str, typer.Option("--env", help="environment: {environments}, or a YAML file")]
SeedOpt = Annotated[int, typer.Option("--seed", help="instance seed", min=0)]


def _load(env: str):  # type: ignore[no-untyped-def]
    from common.config import ConfigError, load_environment

    try:
        return load_environment(env)
    except ConfigError as err:
        raise typer.BadParameter(str(err), param_hint="--env") from None


def plume(
    env: EnvOpt = "stable",
    seed: SeedOpt = 1,
    out: Annotated[Path, typer.Option("--out", help=FIGURE_HELP)] = Path("plume.png"),
    cell: Annotated[float, typer.Option("--cell", help="map cell size (m)", min=0.05)] = 0.5,
) -> None:
    """Picture of an instance's time-averaged concentration and detection frequency."""
    from common.sim import generate_instance, plume_maps
    from common.viz import plot_plume

    config = _load(env)
    inst = generate_instance(config, seed)
    maps = plume_maps(inst.tape, inst.world, cell_m=cell)
    path = plot_plume(config, seed, maps, inst.tape.sources, out)
    src = ", ".join(f"({x:.2f}, {y:.2f})" for x, y in inst.tape.sources)
    typer.echo(f"{config.name} seed {seed}: source at {src} m; "
               f"{inst.nbytes / 1e6:.2f} MB tape; wrote {path}")


def demo(
    env: EnvOpt = "stable",
    seed: SeedOpt = 1,
    start: Annotated[str, typer.Option("--start", help="start region of the environment: "
                                       "{starts}")] = "corner",
    robots: Annotated[int, typer.Option("--robots", min=1, max=64, help="robots searching "
                                        "at once")] = 3,
    out: Annotated[Path, typer.Option("--out", help=FIGURE_HELP)] = Path("demo.png"),
) -> None:
    """Run the scripted surge/cast controller on one instance and draw the searches."""
    import numpy as np

    from common.sim import generate_instance, plume_maps, start_poses, surge_cast_episode
    from common.viz import plot_plume

    config = _load(env)
    inst = generate_instance(config, seed)
    trajectories, found = [], 0
    for evaluation in range(2):  # odd and even evaluations: both corners
        rng = np.random.default_rng([seed, evaluation])
        poses = start_poses(config, start, evaluation, robots, rng)
        success, final, traj = surge_cast_episode(inst.tape, inst.world, poses,
                                                  config.n_steps, True)
        trajectories.append(traj)
        found += int(np.sum(success >= 0))
        for r in range(robots):
            d = float(np.min(np.hypot(*(final[r, :2] - inst.tape.sources).T)))
            outcome = (f"found the source at t = {success[r] * config.dt_s:.1f} s"
                       if success[r] >= 0 else f"not found, {d:.2f} m away at the limit")
            typer.echo(f"evaluation {evaluation + 1}, robot {r + 1}: {outcome}")
    maps = plume_maps(inst.tape, inst.world)
    path = plot_plume(config, seed, maps, inst.tape.sources, out, trajectories,
                      title=f"surge/cast on {config.name} (seed {seed}), {start} starts: "
                      f"2 evaluations overlaid (robot k has one colour in both), the source "
                      f"found by {found} of {2 * robots} searches")
    typer.echo(f"wrote {path}")


def bench_sim_command(
    as_json: Annotated[bool, typer.Option("--json", help="end with one JSON line")] = False,
    repeats: Annotated[int, typer.Option("--repeats", min=1, help="timed repeats")] = 5,
    episodes: Annotated[int, typer.Option("--episodes", min=1, help="episodes per repeat")]
    = 200,
) -> None:
    """Generation time and memory per instance; playback × real time (stable, meandering)."""
    from common.benchmarking import bench_sim

    result = bench_sim(repeats=repeats, episodes=episodes)
    print_figures(result, as_json)


def register(app: typer.Typer, bench: typer.Typer) -> None:
    """Add this module's commands to the CLI (`bench`: the `plumeforge bench` group)."""
    app.command()(plume)
    app.command()(demo)
    bench.command("sim")(bench_sim_command)
