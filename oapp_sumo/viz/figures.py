"""The paper's figures (Figs. 2-9) from run folders; :func:`make_all` writes them and the GIF.

Headless: matplotlib's object API on the Agg canvas (no pyplot, no display, the global
backend is left alone). Looks and time-plot helpers are in :mod:`oapp_sumo.viz.style`, the
top-down view in :mod:`oapp_sumo.viz.topdown`, the GIF in :mod:`oapp_sumo.viz.animation`.
Every run folder holds ``summary.json``, ``trace.csv`` (columns
:data:`oapp_sumo.config.run_folder.TRACE_COLUMNS`), ``config.yaml`` and, if the run had an
:class:`~oapp_sumo.sim.recording.EncounterRecorder`, ``encounter.npz``. :func:`make_all`
writes every figure; a planner missing from ``runs`` loses its line, a figure whose data is
missing says so on the canvas.

Conventions: time in seconds, angles in degrees, speeds in m/s, virtual forces in field
units per metre (the potentials are dimensionless field units). Top-down views and
trajectories are in the road frame (s along lane 0's centre line, d to the left).
The moments the occlusion flag (some vehicle occluded) of the reference run (PF-OAPP if
present) changes are drawn as vertical lines on every time plot.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon

from oapp_sumo.config.loader import build_dataclass
from oapp_sumo.config.run_folder import CONFIG_FILE, Encounter, RunFolder
from oapp_sumo.core import rss
from oapp_sumo.core.dynamics import BicycleParams
from oapp_sumo.core.frames import Centerline
from oapp_sumo.core.occlusion import box_corners
from oapp_sumo.core.perception import Label
from oapp_sumo.core.potential import (
    FieldParams,
    Obstacles,
    RoadGeometry,
    ellipse_semi_axes,
    universal_potential,
)
from oapp_sumo.viz.animation import make_gif
from oapp_sumo.viz.style import (
    LINE_STYLE,
    RC,
    flag_changes,
    lane_lines,
    legend_below,
    line_style,
    new_figure,
    no_data,
    present,
    run_style,
    save_figure,
    time_axes,
    time_plot,
)
from oapp_sumo.viz.topdown import FUTURE_LINE, TopDown, legend_handles, scene_at

__all__ = ["FIGURES", "make_all"]

FIGURES = {
    "fig2": "fig2_potential_field.png",
    "fig3": "fig3_scenario.png",
    "fig4": "fig4_forces_at_emergence.png",
    "fig5": "fig5_trajectories.png",
    "fig6": "fig6_vehicle_states.png",
    "fig7": "fig7_virtual_forces.png",
    "fig8": "fig8_alpha.png",
    "fig9": "fig9_occlusion_flag.png",
    "gif": "encounter.gif",
}
FIG3_FUTURE_S = 3.0
"""How far ahead [s] Fig. 3 draws the hidden car's track from just before its emergence."""
FIG2_MIN_CLEARANCE_M = 0.1
"""Smallest clearance [m] between the ego's body and a road edge shown in Fig. 2."""
OTHER_LINE = {"color": "#8c8c8c", "linewidth": 1.0, "linestyle": "--"}
"""Style of the other vehicles' tracks in Fig. 5."""

FIG5_OFF_ROAD_VIEW_M = 4.0
"""[m] how far beyond the road's edges Fig. 5 shows the ego's tracks."""


# ------------------------------------------------------------------------------- data
def _field_params(runs: Mapping[str, RunFolder]) -> tuple[FieldParams, rss.RSSParams, float]:
    """Field and RSS parameters and the ego width [m] of PF-OAPP (its run, else its YAML).

    Parameters read back from a run's ``config.yaml`` go through the strict loader, so a
    damaged file is a one-line error naming it, never a silently wrong figure.
    """
    for name in ("pf-oapp", *runs):
        run = runs.get(name)
        sections = run.planner_sections() if run else None
        planner = (sections or {}).get("planner")
        if (
            run is not None
            and isinstance(planner, Mapping)
            and isinstance(planner.get("field"), Mapping)
        ):
            src = str(run.folder / CONFIG_FILE)
            veh = build_dataclass(
                BicycleParams, sections.get("vehicle") or {}, src, "planner.vehicle."
            )
            return (
                build_dataclass(FieldParams, planner["field"], src, "planner.planner.field."),
                build_dataclass(
                    rss.RSSParams, planner.get("rss") or {}, src, "planner.planner.rss."
                ),
                veh.width_m,
            )
    from oapp_sumo.config.parameter_sets import resolve_planner

    ps = resolve_planner("pf-oapp")
    cfg = ps.planner_config
    if cfg is None:  # pragma: no cover - the built-in set always has one
        return FieldParams(), rss.RSSParams(), ps.vehicle.width_m
    return cfg.field, cfg.rss, ps.vehicle.width_m


def _road(runs: Mapping[str, RunFolder]) -> RoadGeometry:
    """The road cross-section of the recorded runs (the paper's three lanes otherwise)."""
    for run in runs.values():
        enc = run.encounter
        if enc is not None and enc.marking_d_m.size >= 2:
            m = np.sort(enc.marking_d_m)
            return RoadGeometry(
                y_lower_m=float(m[0]),
                y_upper_m=float(m[-1]),
                lane_width_m=float(m[1] - m[0]),
            )
    return RoadGeometry()


def _reference(runs: Mapping[str, RunFolder]) -> RunFolder | None:
    """The run whose occlusion flag and emergence time are marked: PF-OAPP if present."""
    if "pf-oapp" in runs:
        return runs["pf-oapp"]
    return next(iter(runs.values()), None)


def _off_edges(runs: Mapping[str, RunFolder]) -> dict[str, np.ndarray]:
    """Per planner, rows where the road-edge term of the field is zero (body beyond d_0).

    Without a cut-off d_0, rows where the body keeps d_min from both edges.
    """
    params, _, width_m = _field_params(runs)
    road = _road(runs)
    reach = params.edge_cutoff_m or params.edge_min_clearance_m
    out = {}
    for name, run in runs.items():
        d = run.trace["d_m"]
        clear = np.minimum(d - road.y_lower_m, road.y_upper_m - d) - 0.5 * width_m
        out[name] = clear >= reach
    return out


def _nothing_to_draw(fig: Figure, axes: Sequence[Axes], text: str, path: Path) -> Path:
    """Save ``fig`` with ``text`` on every one of its ``axes``."""
    for ax in axes:
        no_data(ax, text)
    return save_figure(fig, path)


def _emergence_row(run: RunFolder) -> int | None:
    """The trace row of the run's first emergence, None without one."""
    t_e = run.emergence_s
    return None if t_e is None else run.row_at(t_e)


def _box_polygon(box: np.ndarray, **kw: Any) -> Polygon:
    return Polygon(box_corners(np.asarray(box, float).reshape(1, 5))[0], closed=True, **kw)


# ------------------------------------------------------------------------------ Fig. 2
def fig2_potential_field(runs: Mapping[str, RunFolder], path: Path) -> Path:
    """Paper Fig. 2: the universal potential of a three-lane road and one obstacle.

    The obstacle is a car in the middle lane at 26 m/s with the ego at 30 m/s behind it (the
    paper's speeds); its RSS ellipse comes from the RSS safe distances. The receding-goal
    attraction of Eq. 1 is constant over the plane and left out.
    """
    params, rss_params, ego_width_m = _field_params(runs)
    road = _road(runs)
    v_ego_mps, v_ob_mps = 30.0, 26.0
    length_m, width_m = 4.5, 1.8
    sigma_x = float(rss.longitudinal_safe_distance(v_ego_mps, v_ob_mps, rss_params))
    sigma_y = float(rss.lateral_safe_distance(0.0, 0.0, rss_params))
    a_x, a_y = ellipse_semi_axes(sigma_x, sigma_y, length_m, ego_width_m, length_m, width_m, params)
    ob_x = float(a_x) + 20.0
    lane_y = road.lane_centers_y_m
    ob_y = float(lane_y[len(lane_y) // 2])
    obstacles = Obstacles(
        np.array([ob_x]),
        np.array([ob_y]),
        np.atleast_1d(a_x),
        np.atleast_1d(a_y),
        np.ones(1),
        np.ones(1),
    )
    xs = np.linspace(0.0, 2.0 * ob_x, 241)
    # Where the ego's centre can be: at least a tenth of a metre between body and road edge.
    clear = 0.5 * ego_width_m + FIG2_MIN_CLEARANCE_M
    ys = np.linspace(road.y_lower_m + clear, road.y_upper_m - clear, 161)
    gx, gy = np.meshgrid(xs, ys)
    u = universal_potential(gx, gy, road, ego_width_m, obstacles, params)

    fig = new_figure(12.0, 8.6)
    gs = fig.add_gridspec(2, 1, height_ratios=[1.2, 1.0])
    ax3 = fig.add_subplot(gs[0, 0], projection="3d")
    surface = ax3.plot_surface(
        gx, gy, u, cmap="viridis", linewidth=0, antialiased=True, rcount=90, ccount=160
    )
    surface.set_clip_on(False)  # the zoomed box reaches past the axes' clip box
    ax3.set_xlabel("X, along the road [m]", labelpad=14)
    ax3.set_ylabel("Y, across [m]", labelpad=6)
    ax3.set_zlabel("U_N [field units]", labelpad=4)
    ax3.set_box_aspect((3.2, 1.0, 0.8), zoom=1.3)
    ax3.view_init(elev=30, azim=-70)
    ax3.set_proj_type("ortho")
    ax3.set_xlim(xs[0], xs[-1])
    ax3.set_ylim(ys[0], ys[-1])
    ax3.set_zlim(0.0, float(u.max()))
    ax3.set_yticks(road.lane_centers_y_m)
    ax3.set_title("(a) universal potential U_N = road edges + lane markings + obstacle (Eqs. 2-5)")
    ax = fig.add_subplot(gs[1, 0])
    cf = ax.contourf(gx, gy, u, levels=30, cmap="viridis")
    fig.colorbar(cf, ax=ax, label="U_N [field units]", pad=0.01)
    for yk in road.marking_y_m(include_edges=False):
        ax.axhline(yk, color="white", linewidth=0.8, linestyle="--", alpha=0.8)
    ax.add_patch(
        _box_polygon(
            np.array([ob_x, ob_y, length_m, width_m, 0.0]),
            facecolor="#ff7f0e",
            edgecolor="black",
            zorder=3,
        )
    )
    t = np.linspace(0.0, 2.0 * math.pi, 200)
    ax.plot(
        ob_x + float(a_x) * np.cos(t),
        ob_y + float(a_y) * np.sin(t),
        color="white",
        linewidth=1.2,
    )
    ax.annotate(
        "RSS-safe ellipse: U_OB = 0 outside",
        (ob_x - 0.6 * float(a_x), ob_y + 0.8 * float(a_y)),
        xytext=(ob_x - 0.95 * float(a_x), ys[-1] - 0.25),
        color="white",
        fontsize=9,
        va="top",
        arrowprops={"arrowstyle": "-", "color": "white", "linewidth": 0.8},
    )
    ax.annotate(
        "obstacle",
        (ob_x, ob_y - 0.5 * width_m),
        xytext=(ob_x + 8.0, ys[0] + 0.15),
        color="white",
        fontsize=9,
        arrowprops={"arrowstyle": "-", "color": "white", "linewidth": 0.8},
    )
    ax.set_xlim(xs[0], xs[-1])
    ax.set_ylim(ys[0], ys[-1])
    ax.set_xlabel("X, along the road [m]")
    ax.set_ylabel("Y, across the road [m]")
    ax.set_title(
        f"(b) top view (Y stretched); obstacle in the middle lane at {v_ob_mps:.0f} m/s, ego at "
        f"{v_ego_mps:.0f} m/s: RSS safe distances σx = {sigma_x:.1f} m, σy = {sigma_y:.2f} m"
    )
    ax.grid(False)
    fig.suptitle(
        "Fig. 2: universal potential field of the road and one obstacle\n"
        f"over the positions of the ego's centre (body ≥ {FIG2_MIN_CLEARANCE_M:.1f} m from the "
        "road edges); the receding-goal attraction of Eq. 1 is constant and left out"
    )
    return save_figure(fig, path)


# ------------------------------------------------------------------------------ Fig. 3
def _future_track(enc: Encounter, vid: str, step: int, horizon_s: float) -> np.ndarray:
    t_end = enc.time_s[step] + horizon_s
    pts = []
    for k in range(step, len(enc)):
        if enc.time_s[k] > t_end:
            break
        ids, boxes, _ = enc.vehicles(k)
        if vid in ids:
            pts.append(boxes[ids.index(vid), :2])
    return np.asarray(pts).reshape(-1, 2)


def fig3_scenario(runs: Mapping[str, RunFolder], path: Path) -> Path:
    """Paper Fig. 3: the scenario at the start and just before the hidden car emerges."""
    ref = _reference(runs)
    fig = new_figure(12.0, 6.4)
    axes = fig.subplots(2, 1)
    if ref is None or ref.encounter is None:
        return _nothing_to_draw(fig, axes, "no encounter.npz recorded", path)
    enc = ref.encounter
    t_e = ref.emergence_s
    hidden = (ref.summary.get("emergence_vehicles") or [None])[0]
    if t_e is not None:
        before = max(enc.step_at(t_e) - 1, 0)
        title_b = (
            f"(b) t = {enc.time_s[before]:.2f} s, just before the hidden car emerges "
            f"(t = {t_e:.2f} s); dotted: its next {FIG3_FUTURE_S:.0f} s"
        )
    else:
        occ = [k for k in range(len(enc)) if np.any(enc.vehicles(k)[2] == Label.OCCLUDED)]
        before = occ[len(occ) // 2] if occ else len(enc) // 2
        title_b = f"(b) t = {enc.time_s[before]:.2f} s (no emergence in this run)"
    steps = [(0, f"(a) t = {enc.time_s[0]:.2f} s: start"), (before, title_b)]
    for ax, (step, title) in zip(axes, steps, strict=True):
        sc = scene_at(enc, step)
        top = TopDown(ax, enc)
        view = top.view(sc.ego_box)
        xs = [view.xy(sc.ego_box[:2])[None, :]]
        if len(sc.ids):
            xs.append(view.xy(sc.boxes[:, :2]))
        future = None
        if step == before and hidden is not None and t_e is not None:
            future = {hidden: _future_track(enc, hidden, step, FIG3_FUTURE_S)}
            xs.append(view.xy(future[hidden]))
        x_all = np.concatenate(xs)[:, 0]
        ax.set_xlim(float(x_all.min()) - 15.0, float(x_all.max()) + 15.0)
        top.draw(sc, view, future_xy=future)
        ax.set_title(f"{line_style(ref.name)['label']} run: {title}", loc="left")
    labels_seen = sorted({int(v) for v in enc.veh_label} | {int(Label.VISIBLE)})
    handles = legend_handles(labels_seen)
    if t_e is not None:
        handles.append(Line2D([], [], **FUTURE_LINE, label="its next move"))
    legend_below(fig, handles, ncol=min(len(handles), 8))
    fig.suptitle("Fig. 3: the occlusion scenario; the blind area seen from the ego is shaded")
    return save_figure(fig, path)


# ------------------------------------------------------------------------------ Fig. 4
FORCE_PARTS = (
    ("force_attractive_x", "attraction\nF_AT,x"),
    ("force_obstacles_x", "obstacles\nF_OB,x"),
    ("fx", "net\nF_N,x"),
    ("force_edge_y", "road edges\nF_RE,y"),
    ("force_divider_y", "lane markings\nF_LD,y"),
    ("force_obstacles_y", "obstacles\nF_OB,y"),
    ("fy", "net\nF_N,y"),
)


def fig4_forces_at_emergence(runs: Mapping[str, RunFolder], path: Path) -> Path:
    """Paper Fig. 4: the virtual forces on the ego when the hidden car emerges, decomposed.

    Conventional PF (the PF-SP run) next to PF-OAPP, at the first emergence of the PF-OAPP
    run: grouped bars of the x (a) and y (b) components, and (c) the obstacle force as a
    vector in the (F_x, F_y) plane.
    """
    ref = _reference(runs)
    t_e = ref.emergence_s if ref is not None else None
    pairs = [
        (n, lab)
        for n, lab in (("pf-sp", "conventional PF (PF-SP)"), ("pf-oapp", "PF-OAPP"))
        if n in runs
    ]
    fig = new_figure(13.0, 5.0)
    axes = fig.subplots(1, 3, width_ratios=[3.0, 4.0, 2.6])
    if not pairs or ref is None:
        return _nothing_to_draw(fig, axes, "no PF-SP or PF-OAPP run", path)
    if t_e is None:
        base = runs[pairs[0][0]]
        t_at = float(base.time_s[int(np.argmax(np.abs(base.trace["force_obstacles_y"])))])
        when = f"no emergence: shown at t = {t_at:.2f} s (largest lateral obstacle force)"
    else:
        t_at = t_e
        when = f"at the emergence of the hidden car, t = {t_e:.2f} s"
    rows = {name: runs[name].row_at(t_at) for name, _ in pairs}
    width = 0.8 / len(pairs)
    for ax, parts, title in (
        (axes[0], FORCE_PARTS[:3], "(a) longitudinal components"),
        (axes[1], FORCE_PARTS[3:], "(b) lateral components"),
    ):
        x = np.arange(len(parts))
        all_vals = [0.0]
        for j, (name, label) in enumerate(pairs):
            vals = [float(runs[name].trace[c][rows[name]]) for c, _ in parts]
            all_vals += vals
            bars = ax.bar(
                x + (j - 0.5 * (len(pairs) - 1)) * width,
                vals,
                width,
                color=LINE_STYLE[name]["color"],
                edgecolor="black",
                linewidth=0.6,
                label=label,
            )
            ax.bar_label(bars, fmt="%.3f", fontsize=7.5, padding=2)
        lo, hi = min(all_vals), max(all_vals)
        pad = 0.18 * max(hi - lo, 1e-6)
        ax.set_ylim(lo - pad, hi + pad)
        ax.set_xticks(x, [lab for _, lab in parts], fontsize=8.5)
        ax.axhline(0.0, color="black", linewidth=0.8)
        ax.set_ylabel("virtual force [field units / m]")
        ax.set_title(title)
        ax.grid(axis="x", visible=False)
    axes[0].legend(loc="upper right", fontsize=8)
    # (c) the obstacle force vector of each approach.
    ax = axes[2]
    reach = 1e-6
    for name, label in pairs:
        trace, i = runs[name].trace, rows[name]
        fx, fy = float(trace["force_obstacles_x"][i]), float(trace["force_obstacles_y"][i])
        reach = max(reach, abs(fx), abs(fy))
        color = LINE_STYLE[name]["color"]
        ax.annotate(
            "",
            (fx, fy),
            xytext=(0.0, 0.0),
            arrowprops={"arrowstyle": "-|>", "color": color, "linewidth": 2},
        )
        ax.plot([], [], color=color, linewidth=2, label=label)
    lim = 1.25 * reach
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="black", linewidth=0.6)
    ax.axvline(0.0, color="black", linewidth=0.6)
    ax.set_xlabel("F_OB,x [field units / m]")
    ax.set_ylabel("F_OB,y [field units / m]")
    ax.set_title("(c) obstacle force vector")
    ax.legend(loc="upper left", fontsize=8)
    if "pf-oapp" in rows:
        trace, i = runs["pf-oapp"].trace, rows["pf-oapp"]
        ax.text(
            0.02,
            0.02,
            f"PF-OAPP: α1 = {trace['alpha1'][i]:.2f}, α2 = {trace['alpha2'][i]:.2f}",
            transform=ax.transAxes,
            fontsize=8.5,
            va="bottom",
        )
    fig.suptitle(f"Fig. 4: virtual forces on the ego {when}")
    return save_figure(fig, path)


# ------------------------------------------------------------------------------ Fig. 5
def fig5_trajectories(runs: Mapping[str, RunFolder], path: Path) -> Path:
    """Paper Fig. 5: the ego's trajectories of the three planners over the lanes (road frame)."""
    road = _road(runs)
    ref = _reference(runs)
    fig = new_figure(12.0, 4.6)
    ax = fig.add_subplot()
    s_all: list[np.ndarray] = []
    for name in present(runs):
        run = runs[name]
        s, d = run.trace["s_m"], run.trace["d_m"]
        s_all.append(s)
        ax.plot(s, d, **run_style(run))
        i = _emergence_row(run)
        if i is not None:
            ax.plot(s[i], d[i], marker="o", color=line_style(name)["color"], markersize=5, zorder=5)
    # The other vehicles of the reference run, in the road frame.
    enc = ref.encounter if ref is not None else None
    if enc is not None and enc.centerline_xy.shape[0] >= 2:
        line = Centerline(enc.centerline_xy)
        for vid in enc.ids:
            rows = np.flatnonzero(np.asarray(enc.ids)[enc.veh_id] == vid)
            if rows.size < 2:
                continue
            xy = enc.veh_box[rows, :2]
            s_v, d_v, _ = line.to_frenet(xy[:, 0], xy[:, 1])
            ax.plot(s_v, d_v, **OTHER_LINE, zorder=1)
            ax.annotate(
                vid,
                (float(s_v[0]), float(d_v[0])),
                xytext=(0, 3),
                textcoords="offset points",
                fontsize=8,
                color="#555555",
            )
        ax.plot([], [], **OTHER_LINE, label="other vehicles")
    if ref is not None and ref.emergence_s is not None:
        ax.plot([], [], marker="o", color="#555555", linestyle="none", label="ego at emergence")
    lane_lines(
        ax,
        road.marking_y_m(include_edges=True),
        {"color": "#333333", "linewidth": 1.3, "linestyle": "-", "zorder": 0},
        {"color": "#999999", "linewidth": 0.9, "linestyle": "--", "zorder": 0},
    )
    for k, yc in enumerate(road.lane_centers_y_m):
        ax.text(
            1.005,
            yc,
            f"lane {k}",
            transform=ax.get_yaxis_transform(),
            fontsize=8,
            color="#555555",
            va="center",
        )
    if s_all:
        s_cat = np.concatenate(s_all)
        ax.set_xlim(float(s_cat.min()), float(s_cat.max()))
    d_all = [runs[n].trace["d_m"] for n in runs]
    d_cat = np.concatenate(d_all) if d_all else np.zeros(0)
    lo = min(road.y_lower_m - 0.5, float(d_cat.min()) - 0.3) if d_cat.size else road.y_lower_m
    hi = max(road.y_upper_m + 0.5, float(d_cat.max()) + 0.3) if d_cat.size else road.y_upper_m
    # A run that drives on far off the road (the paper protocol, ego.off_road_end_m: null)
    # would squeeze the lanes to a line: the view ends FIG5_OFF_ROAD_VIEW_M beyond the edges,
    # and the run's farthest point beyond it is written where it leaves the view.
    lo = max(lo, road.y_lower_m - FIG5_OFF_ROAD_VIEW_M)
    hi = min(hi, road.y_upper_m + FIG5_OFF_ROAD_VIEW_M)
    for name in present(runs):
        s, d = runs[name].trace["s_m"], runs[name].trace["d_m"]
        out = np.flatnonzero((d < lo) | (d > hi))
        if not out.size:
            continue
        i = int(out[0])
        far = float(d[np.argmax(np.abs(d))])
        ax.annotate(
            f"{line_style(name).get('label', name)} beyond the view: to d = {far:.1f} m",
            (float(s[i]), float(np.clip(d[i], lo, hi))),
            xytext=(6, -12 if d[i] > hi else 6),  # inside the axes
            textcoords="offset points",
            fontsize=8,
            color=line_style(name)["color"],
        )
    ax.set_ylim(lo, hi)
    ax.set_xlabel("s, along the road [m]")
    ax.set_ylabel("d, across the road [m]")
    ax.grid(axis="y", visible=False)
    legend_below(fig, ax, ncol=6)
    ax.set_title("Fig. 5: trajectories of the ego (the y axis is stretched)")
    return save_figure(fig, path)


# ------------------------------------------------------------------------------ Fig. 6
def fig6_vehicle_states(
    runs: Mapping[str, RunFolder], path: Path, changes: Sequence[tuple[float, bool]]
) -> Path:
    """Paper Fig. 6: sideslip, yaw, front steering and longitudinal speed over time."""
    fig = new_figure(12.0, 7.6)
    axes = fig.subplots(2, 2, sharex=True)
    for ax, column, ylabel, title in (
        (axes[0, 0], "sideslip_deg", "sideslip angle β [deg]", "(a) sideslip angle"),
        (axes[0, 1], "yaw_rel_deg", "yaw angle ψ (to the road) [deg]", "(b) yaw angle"),
        (axes[1, 0], "steer_deg", "front tyre steering angle δ [deg]", None),
        (axes[1, 1], "speed_mps", "longitudinal speed v_x [m/s]", "(d) longitudinal speed"),
    ):
        time_plot(ax, runs, column, ylabel, changes, title=title)
    ax = axes[1, 0]
    limit = next((r.steer_limit_deg for r in runs.values()), 10.0)
    for sign in (1.0, -1.0):
        ax.axhline(
            sign * limit,
            color="#555555",
            linewidth=1.4,
            linestyle="-",
            label=f"steering limit ±{limit:.0f}°" if sign > 0 else None,
        )
    ax.set_ylim(-1.15 * limit, 1.15 * limit)
    ax.set_title("(c) front tyre steering angle")
    for a in axes[0]:
        a.set_xlabel("")
    legend_below(fig, ax)
    fig.suptitle("Fig. 6: motion states of the ego with PF-CS, PF-SP and PF-OAPP")
    return save_figure(fig, path)


# ------------------------------------------------------------------------------ Fig. 7
def fig7_virtual_forces(
    runs: Mapping[str, RunFolder], path: Path, changes: Sequence[tuple[float, bool]]
) -> Path:
    """Paper Fig. 7: the longitudinal (a) and lateral (b) net virtual force over time."""
    fig = new_figure(11.0, 7.0)
    axes = fig.subplots(2, 1, sharex=True)
    on_road = _off_edges(runs)
    for ax, column, ylabel, title in (
        (axes[0], "fx", "F_N,x [field units / m]", "(a) longitudinal virtual force"),
        (axes[1], "fy", "F_N,y [field units / m]", "(b) lateral virtual force"),
    ):
        time_plot(ax, runs, column, ylabel, changes, scale_mask=on_road, title=title)
    axes[0].set_xlabel("")
    legend_below(fig, axes[1])
    fig.suptitle("Fig. 7: virtual forces of PF-CS, PF-SP and PF-OAPP")
    return save_figure(fig, path)


# ------------------------------------------------------------------------------ Fig. 8
def fig8_alpha(
    runs: Mapping[str, RunFolder], path: Path, changes: Sequence[tuple[float, bool]]
) -> Path:
    """Paper Fig. 8: alpha1 and alpha2 of PF-OAPP over time."""
    fig = new_figure(11.0, 4.6)
    ax = fig.add_subplot()
    run = runs.get("pf-oapp")
    if run is None:
        no_data(ax, "no PF-OAPP run")
    else:
        t = run.time_s
        ax.plot(t, run.trace["alpha1"], color="#1f77b4", linewidth=1.8, label="α1 (longitudinal)")
        ax.plot(
            t,
            run.trace["alpha2"],
            color="#ff7f0e",
            linewidth=1.8,
            linestyle="--",
            label="α2 (lateral)",
        )
        ax.axhline(1.0, color="#999999", linewidth=0.8)
        ax.axhline(0.5, color="#999999", linewidth=0.8, linestyle=":")
        i = _emergence_row(run)
        if i is not None:
            for col, off in (("alpha1", 8), ("alpha2", -14)):
                v = float(run.trace[col][i])
                ax.annotate(
                    f"{v:.2f}",
                    (t[i], v),
                    xytext=(6, off),
                    textcoords="offset points",
                    fontsize=9,
                    arrowprops={"arrowstyle": "-", "color": "#555555", "linewidth": 0.7},
                )
        else:
            ax.text(0.01, 0.95, "no emergence", transform=ax.transAxes, va="top")
    time_axes(ax, changes, "weight α [-]")
    top = float(np.nanmax(run.trace["alpha1"])) if run is not None else 1.0
    ax.set_ylim(0.0, max(1.5, 1.1 * top))
    legend_below(fig, ax, ncol=4)
    ax.set_title("Fig. 8: α1 and α2 of PF-OAPP (1 while no obstacle is labelled emerged)")
    return save_figure(fig, path)


# ------------------------------------------------------------------------------ Fig. 9
def fig9_occlusion_flag(
    runs: Mapping[str, RunFolder], path: Path, changes: Sequence[tuple[float, bool]]
) -> Path:
    """Paper Fig. 9: the occlusion flag (a) and the emerged label (b) over time."""
    fig = new_figure(11.0, 5.6)
    axes = fig.subplots(2, 1, sharex=True)
    names = present(runs)
    for ax, col, ylabel, title in (
        (
            axes[0],
            "occluded_count",
            "occlusion flag [-]",
            "(a) occlusion flag: 1 = a car is hidden",
        ),
        (axes[1], "emerged_count", "emerged flag [-]", "(b) a car is labelled emerged"),
    ):
        for k, name in enumerate(names):
            run = runs[name]
            flag = (run.trace[col] > 0).astype(float)
            off = 0.03 * (k - 0.5 * (len(names) - 1))  # keep coinciding steps apart
            ax.step(run.time_s, flag + off, where="post", **run_style(run))
        time_axes(ax, changes, ylabel)
        ax.set_yticks([0.0, 1.0])
        ax.set_ylim(-0.2, 1.25)
        ax.set_title(title)
    axes[0].set_xlabel("")
    legend_below(fig, axes[1])
    fig.suptitle(
        "Fig. 9: occlusion flag (0→1: the occlusion appears; 1→0: it disappears); "
        "the planners' lines are offset slightly to stay apart"
    )
    return save_figure(fig, path)


# ---------------------------------------------------------------------------- make_all
def make_all(
    out_dir: Path, runs: Mapping[str, RunFolder], keys: Collection[str] | None = None
) -> dict[str, Path]:
    """Write every figure of the paper (and the GIF) into ``out_dir``; key -> file path.

    ``runs`` maps a planner name (``pf-cs``, ``pf-sp``, ``pf-oapp``) to its run folder, read
    with :func:`oapp_sumo.config.run_folder.read_run_folder`. ``keys`` (of :data:`FIGURES`)
    draws only those; the same pixels as when all are drawn.
    The GIF is made from the PF-OAPP run (else the first with an ``encounter.npz``) and left
    out when no run recorded one.
    """
    wanted = set(FIGURES if keys is None else keys)
    if unknown := wanted - set(FIGURES):
        raise ValueError(f"unknown figure keys {sorted(unknown)}; expected some of {list(FIGURES)}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ref = _reference(runs)
    changes = flag_changes(ref) if ref is not None else []
    drawers: dict[str, Callable[[Path], Path]] = {
        "fig2": lambda path: fig2_potential_field(runs, path),
        "fig3": lambda path: fig3_scenario(runs, path),
        "fig4": lambda path: fig4_forces_at_emergence(runs, path),
        "fig5": lambda path: fig5_trajectories(runs, path),
        "fig6": lambda path: fig6_vehicle_states(runs, path, changes),
        "fig7": lambda path: fig7_virtual_forces(runs, path, changes),
        "fig8": lambda path: fig8_alpha(runs, path, changes),
        "fig9": lambda path: fig9_occlusion_flag(runs, path, changes),
    }
    written: dict[str, Path] = {}
    with matplotlib.rc_context(RC):
        for key, draw in drawers.items():
            if key in wanted:
                written[key] = draw(out_dir / FIGURES[key])
        gif_run = runs.get("pf-oapp")
        if gif_run is None or gif_run.encounter is None:
            gif_run = next((r for r in runs.values() if r.encounter is not None), None)
        if gif_run is not None and "gif" in wanted:
            written["gif"] = make_gif(gif_run, out_dir / FIGURES["gif"])
    return written
