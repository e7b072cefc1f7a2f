"""The plume figure of thesis figures 4.1 / 4.8, with optional trajectories."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from common.config import EnvironmentConfig
from common.sim import PlumeMaps

__all__ = ["ROBOT_COLOURS", "plot_plume"]

ROBOT_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown",
                 "tab:pink", "tab:olive", "tab:cyan", "0.3")  # robot r: ROBOT_COLOURS[r % 10]


def _legend(robots: int) -> list[Line2D | Patch]:
    """A legend entry for every kind of mark on the figure."""
    handles: list[Line2D | Patch] = [
        Line2D([], [], ls="", marker="o", mfc="k", mec="w", ms=7, label="source"),
        Patch(fill=False, ec="k", ls="--", label="source region"),
        Patch(fill=False, ec="tab:blue", alpha=0.6, label="start regions")]
    for r in range(min(robots, 5)):
        handles.append(Line2D([], [], color=ROBOT_COLOURS[r], marker="s", ms=4,
                              label=f"robot {r + 1} (■: its start)"))
    if robots > 5:
        handles.append(Line2D([], [], color="0.5", label=f"... {robots} robots in all"))
    if robots:
        handles.append(Line2D([], [], ls="", marker=".", color="gold", ms=6,
                              label="odour sensed"))
    return handles


def _decorate(ax: plt.Axes, config: EnvironmentConfig, maps: PlumeMaps,
              sources: np.ndarray) -> None:
    sp = config.wind.grid_spacing_m
    ny, nx = maps.mean_wind_u.shape
    gx, gy = np.meshgrid(np.arange(nx) * sp, np.arange(ny) * sp)
    inside = (gx <= config.arena.width_m) & (gy <= config.arena.height_m)
    top_speed = max(float(np.hypot(maps.mean_wind_u, maps.mean_wind_v).max()), 1e-6)
    arrows = ax.quiver(gx[inside], gy[inside], maps.mean_wind_u[inside],
                       maps.mean_wind_v[inside], color="0.35", angles="xy", scale_units="xy",
                       scale=top_speed / (0.8 * sp), width=0.004)
    ax.quiverkey(arrows, 0.80, 1.015, top_speed, f"mean wind {top_speed:.2g} m/s",
                 labelpos="E", coordinates="axes", fontproperties={"size": 8})
    for src in config.sources:
        r = src.region
        ax.add_patch(Rectangle((r.x_min, r.y_min), r.x_max - r.x_min, r.y_max - r.y_min,
                               fill=False, ec="k", lw=0.8, ls="--"))
    for rects in config.start_regions.values():
        for r in rects:
            ax.add_patch(Rectangle((r.x_min, r.y_min), r.x_max - r.x_min, r.y_max - r.y_min,
                                   fill=False, ec="tab:blue", lw=0.6, alpha=0.6))
    for o in config.arena.obstacles:
        if o.kind == "rect":
            ax.add_patch(Rectangle((o.x_min, o.y_min), o.x_max - o.x_min, o.y_max - o.y_min,
                                   color="0.2"))
        else:
            ax.add_patch(plt.Circle((o.x, o.y), o.radius_m, color="0.2"))
    ax.plot(sources[:, 0], sources[:, 1], "o", mfc="k", mec="w", ms=7, label="source")
    ax.set_xlim(0, config.arena.width_m)
    ax.set_ylim(0, config.arena.height_m)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def plot_plume(config: EnvironmentConfig, seed: int, maps: PlumeMaps, sources: np.ndarray,
               out: Path, trajectories: list[np.ndarray] | None = None,
               title: str | None = None) -> Path:
    """Two panels: time-averaged concentration (log scale) and detection frequency.

    `trajectories`, if given, are float32 [steps, robots, 3] arrays (x, y,
    sensing) drawn on both panels; sensing steps are marked.
    """
    extent = (0.0, maps.cell_m * maps.mean_concentration.shape[1], 0.0,
              maps.cell_m * maps.mean_concentration.shape[0])
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.4), constrained_layout=True)
    conc = np.where(maps.mean_concentration > 0, maps.mean_concentration, np.nan)
    floor = max(config.sensor.detection_threshold_ngm3 / 100, 1e-3)
    im0 = axes[0].imshow(conc, origin="lower", extent=extent, cmap="Greens",
                         norm=LogNorm(vmin=floor, vmax=max(float(np.nanmax(conc)), floor * 10))
                         if np.isfinite(np.nanmax(conc)) else None)
    fig.colorbar(im0, ax=axes[0], label="mean concentration (ng/m³)", shrink=0.85)
    im1 = axes[1].imshow(maps.detection_frequency, origin="lower", extent=extent,
                         cmap="magma_r", vmin=0, vmax=1)
    fig.colorbar(im1, ax=axes[1], label=f"P(C ≥ {config.sensor.detection_threshold_ngm3:g} ng/m³)",
                 shrink=0.85)
    axes[0].set_title("time-averaged concentration", loc="left")
    axes[1].set_title("binary detection frequency", loc="left")
    for ax in axes:
        _decorate(ax, config, maps, sources)
        for traj in trajectories or []:
            for r in range(traj.shape[1]):
                xy = traj[:, r, :]
                colour = ROBOT_COLOURS[r % len(ROBOT_COLOURS)]
                ax.plot(xy[:, 0], xy[:, 1], "-", color=colour, lw=1.0, alpha=0.85)
                on = xy[:, 2] > 0
                ax.plot(xy[on, 0], xy[on, 1], ".", color="gold", ms=2.5)
                ax.plot(xy[0, 0], xy[0, 1], "s", color=colour, ms=5)
    robots = max((t.shape[1] for t in trajectories or []), default=0)
    axes[1].legend(handles=_legend(robots), loc="upper left", fontsize=7, framealpha=0.85)
    fig.suptitle(title or f"{config.name}, instance seed {seed}")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=200)  # PNG at 200 dpi; SVG and PDF by the file's extension
    plt.close(fig)
    return out
