"""Plots of a study's statistics: a metric against the target traffic density, and the
emergence events of each planner.

The statistics come from :mod:`oapp_sumo.studies.density.aggregate`, which hands each
planner's means and intervals over as a :class:`Curve`; the events from
:mod:`oapp_sumo.studies.density.occlusion` as :class:`EventPoints`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from oapp_sumo.viz.style import save_atomically

__all__ = [
    "DENSITY_LABEL",
    "Curve",
    "EventPoints",
    "plot_curves",
    "plot_events_per_planner",
    "plot_histograms",
]

DENSITY_LABEL = "target traffic density [veh/km/lane]"


@dataclass(frozen=True)
class Curve:
    """One line of a plot: means at ``x`` with the interval [``low``, ``high``] (NaN: none)."""

    x: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray


def plot_curves(
    curves: Mapping[str, Curve], path: Path, *, ylabel: str, title: str, xlabel: str = DENSITY_LABEL
) -> None:
    """One PNG: a line per label of ``curves``, with its interval as a band where it has one."""
    fig = Figure(figsize=(6.4, 4.0), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for label, c in curves.items():
        (line,) = ax.plot(c.x, c.mean, marker="o", label=label)
        band = np.isfinite(c.low) & np.isfinite(c.high)
        if band.any():
            ax.fill_between(c.x, c.low, c.high, where=band, color=line.get_color(), alpha=0.2, lw=0)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    if curves:
        ax.legend()
    fig.tight_layout()
    save_atomically(fig, path)


@dataclass(frozen=True)
class EventPoints:
    """The events of one planner: ``x``, ``y`` per event and a flag drawn in another colour."""

    x: np.ndarray
    y: np.ndarray
    flagged: np.ndarray


def plot_events_per_planner(
    points: Mapping[str, EventPoints],
    path: Path,
    *,
    xlabel: str,
    ylabel: str,
    flag_label: str,
) -> None:
    """One PNG, one panel per planner (shared axes, three per row): a dot per event,
    flagged ones in red."""
    n = max(len(points), 1)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(3.4 * cols + 0.4, 2.7 * rows + 0.2), dpi=100)
    FigureCanvasAgg(fig)
    grid = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False)
    axes = list(grid.ravel())
    for ax in axes[len(points) :]:
        ax.set_visible(False)
    for ax, (label, p) in zip(axes, points.items(), strict=False):
        f = np.asarray(p.flagged, bool)
        ax.scatter(p.x[~f], p.y[~f], s=8, color="0.6", label="other")
        ax.scatter(p.x[f], p.y[f], s=14, color="tab:red", label=flag_label)
        ax.set_title(f"{label}\n{len(p.x)} events, {int(f.sum())} flagged", fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=7)
    for ax in grid[-1]:
        ax.set_xlabel(xlabel, fontsize=8)
    for ax in grid[:, 0]:
        ax.set_ylabel(ylabel, fontsize=8)
    if points:
        axes[0].legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    save_atomically(fig, path)


def plot_histograms(
    values: Mapping[str, Sequence[float]],
    path: Path,
    *,
    bins: Sequence[float],
    xlabel: str,
    title: str,
) -> None:
    """One PNG: a step histogram (counts) per label of ``values``; values beyond the last
    bin edge are counted in the last bin."""
    fig = Figure(figsize=(6.4, 4.0), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    edges = np.asarray(bins, float)
    for label, v in values.items():
        x = np.clip(np.asarray(v, float), edges[0], edges[-1] - 1e-9)
        ax.hist(x, bins=edges, histtype="step", lw=1.5, label=f"{label} (n = {len(x)})")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("runs")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    if values:
        ax.legend()
    fig.tight_layout()
    save_atomically(fig, path)
