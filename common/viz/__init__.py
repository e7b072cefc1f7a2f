"""Figures (matplotlib, Agg backend): plume maps and trajectories."""

from common.viz._plume_figure import plot_plume

__all__ = ["plot_plume"]
