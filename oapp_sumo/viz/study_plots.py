"""Plots of a study's statistics: a metric against the target traffic density.

The statistics come from :mod:`oapp_sumo.studies.density.aggregate`, which hands each
planner's means and intervals over as a :class:`Curve`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["DENSITY_LABEL", "Curve", "plot_curves", "plot_histograms"]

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
    fig.savefig(path)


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
    fig.savefig(path)
