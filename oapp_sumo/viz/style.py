"""Looks and small drawing helpers shared by the figures and the animation.

Colours and line styles of the planners and of the perception labels, matplotlib's rc
settings (:data:`RC`), figure creation on the Agg canvas and saving, the planners' order,
time plots of trace columns and the marking of the occlusion flag's changes on them.
Headless: matplotlib's object API only (no pyplot; the global backend is left alone).
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from oapp_sumo.config.files import atomic_write_bytes
from oapp_sumo.config.run_folder import RunFolder
from oapp_sumo.core.perception import Label

PLANNERS = ("pf-cs", "pf-sp", "pf-oapp")
"""The paper's planners, in the order their lines are drawn (others follow)."""
DPI = 130
"""Resolution [dots per inch] of the PNG figures."""

# The paper's line styles: PF-CS red solid, PF-SP purple dotted, PF-OAPP green chain.
LINE_STYLE: dict[str, dict[str, Any]] = {
    "pf-cs": {"color": "#d62728", "linestyle": "-", "linewidth": 1.6, "label": "PF-CS"},
    "pf-sp": {"color": "#7b3fa0", "linestyle": ":", "linewidth": 2.2, "label": "PF-SP"},
    "pf-oapp": {"color": "#2ca02c", "linestyle": "-.", "linewidth": 1.8, "label": "PF-OAPP"},
}
EGO_COLOR = "#2ca02c"
LABEL_STYLE: dict[int, dict[str, Any]] = {
    int(Label.VISIBLE): {"facecolor": "#1f77b4", "edgecolor": "#0b3c61", "name": "visible"},
    int(Label.OCCLUDED): {
        "facecolor": "#ffffff",
        "edgecolor": "#555555",
        "hatch": "////",
        "linestyle": "--",
        "name": "occluded (hidden from the ego)",
    },
    int(Label.EMERGED): {
        "facecolor": "#ff7f0e",
        "edgecolor": "#8a3f00",
        "name": "emerged from the blind area",
    },
    int(Label.OUT_OF_RANGE): {
        "facecolor": "#c8c8c8",
        "edgecolor": "#8c8c8c",
        "name": "out of sensor range",
    },
}
BLIND_COLOR = "#9fb3c8"
ROAD_COLOR = "#eeeeee"
PATH_COLOR = "#e377c2"
FLAG_STYLE = {
    "on": {"color": "#444444", "linestyle": (0, (1, 2)), "linewidth": 1.2},
    "off": {"color": "#000000", "linestyle": "--", "linewidth": 1.2},
}
RC = {
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "hatch.linewidth": 0.6,
}


def flag_changes(run: RunFolder) -> list[tuple[float, bool]]:
    """Times [s] at which the occlusion flag (occluded_count > 0) changes, with its new value."""
    flag = run.trace["occluded_count"] > 0
    idx = np.flatnonzero(np.diff(flag.astype(np.int8))) + 1
    return [(float(run.time_s[i]), bool(flag[i])) for i in idx]


def new_figure(width_in: float, height_in: float, dpi: float = DPI) -> Figure:
    """A figure with constrained layout on its own Agg canvas (``fig.canvas``)."""
    fig = Figure(figsize=(width_in, height_in), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_atomically(fig: Figure, path: Path, **savefig_kw: Any) -> Path:
    """``fig.savefig`` to ``path`` (its format from the suffix), whole or not at all
    (:func:`~oapp_sumo.config.files.atomic_write_bytes`)."""
    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip(".") or None, **savefig_kw)
    atomic_write_bytes(path, buf.getvalue())
    return path


def save_figure(fig: Figure, path: Path) -> Path:
    """A paper figure to ``path``, white, at :data:`DPI` (:func:`save_atomically`)."""
    return save_atomically(fig, path, dpi=DPI, facecolor="white")


def legend_below(
    fig: Figure, source: Axes | Sequence[Artist], *, ncol: int | None = None, **kw: Any
) -> None:
    """The figure's legend under its axes, without a frame.

    Its entries are those of the axes ``source``, or the artists ``source`` with their labels;
    ``ncol`` is one row of them unless given.
    """
    if isinstance(source, Axes):
        handles, labels = source.get_legend_handles_labels()
    else:
        handles = list(source)
        labels = [h.get_label() for h in handles]
    if ncol is None:
        ncol = len(labels)
    fig.legend(handles, labels, loc="outside lower center", ncol=ncol, frameon=False, **kw)


def lane_lines(
    ax: Axes, ys: Sequence[float], edge: Mapping[str, Any], inner: Mapping[str, Any]
) -> None:
    """Horizontal lines at ``ys``: the first and the last styled ``edge``, the others ``inner``."""
    for k, y in enumerate(ys):
        ax.axhline(y, **(edge if k in (0, len(ys) - 1) else inner))


def time_axes(ax: Axes, changes: Sequence[tuple[float, bool]], ylabel: str) -> None:
    """An axes over time: the occlusion flag's changes marked, the time and ``ylabel`` set."""
    mark_flag(ax, changes)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(ylabel)


def mark_flag(ax: Axes, changes: Sequence[tuple[float, bool]]) -> None:
    """Vertical lines at the occlusion flag's changes, one legend entry per direction."""
    done: set[bool] = set()
    for t, on in changes:
        style = FLAG_STYLE["on" if on else "off"]
        label = None
        if on not in done:
            label = (
                f"occlusion flag 0→1 (t = {t:.2f} s)"
                if on
                else f"occlusion flag 1→0, emergence (t = {t:.2f} s)"
            )
            done.add(on)
        ax.axvline(t, label=label, zorder=1, **style)


def no_data(ax: Axes, text: str) -> None:
    ax.text(
        0.5,
        0.5,
        text,
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize=11,
        color="#555555",
        bbox={"boxstyle": "round", "facecolor": "#f7f7f7", "edgecolor": "#bbbbbb"},
    )


def present(runs: Mapping[str, RunFolder]) -> list[str]:
    order = [p for p in PLANNERS if p in runs]
    return order + [p for p in runs if p not in order]


def line_style(name: str) -> dict[str, Any]:
    return dict(LINE_STYLE.get(name, {"color": "#333333", "linestyle": "-", "label": name}))


def run_style(run: RunFolder) -> dict[str, Any]:
    """Line style of a run; the label says when the run ended early (e.g. left the road)."""
    st = line_style(run.name)
    reason = str(run.summary.get("end_reason", "end_time"))
    off_s = run.summary.get("left_road_at_s")
    if reason not in ("end_time", "end_of_route") and len(run.time_s):
        st["label"] = f"{st['label']} ({reason.replace('_', ' ')} at {run.time_s[-1]:.1f} s)"
    elif off_s is not None:  # the run went on off the road (ego.off_road_end_m)
        st["label"] = f"{st['label']} (off the road from {float(off_s):.1f} s)"
    return st


def time_plot(
    ax: Axes,
    runs: Mapping[str, RunFolder],
    column: str,
    ylabel: str,
    changes: Sequence[tuple[float, bool]],
    names: Sequence[str] | None = None,
    scale_mask: Mapping[str, np.ndarray] | None = None,
    title: str | None = None,
) -> None:
    """Time series of one trace column per planner, with the occlusion flag's changes.

    With ``scale_mask`` (planner -> bool per row) the y range is set from the masked rows
    only, and a note on the axes says that other values are clipped.
    """
    names = present(runs) if names is None else names
    drawn = False
    scaled: list[np.ndarray] = []
    beyond = 0.0
    for name in names:
        run = runs[name]
        if column in run.trace:
            v = run.trace[column]
            ax.plot(run.time_s, v, **run_style(run))
            drawn = True
            if scale_mask is not None and name in scale_mask:
                keep = scale_mask[name]
                scaled.append(v[keep])
                if (~keep).any():
                    beyond = max(beyond, float(np.max(np.abs(v[~keep]))))
    time_axes(ax, changes, ylabel)
    if title is not None:
        ax.set_title(title)
    if not drawn:
        no_data(ax, f"no run has '{column}'")
    if scaled and np.concatenate(scaled).size:
        vals = np.concatenate(scaled)
        lo, hi = float(vals.min()), float(vals.max())
        pad = 0.08 * max(hi - lo, 1e-3)
        if beyond > max(abs(lo), abs(hi)):
            ax.set_ylim(lo - pad, hi + pad)
            ax.text(
                0.995,
                0.97,
                f"clipped: up to |{beyond:.3g}| near a road edge (edge term of Eq. 2)",
                transform=ax.transAxes,
                ha="right",
                va="top",
                fontsize=8,
                color="#555555",
            )
