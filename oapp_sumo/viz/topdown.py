"""The top-down view of a recorded encounter: road, vehicles by label, blind area, path.

Scenes (:class:`Scene`, one recorded instant) are drawn in the road frame around the ego
(:class:`View`) by :class:`TopDown`, for Fig. 3 and for the animation.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import matplotlib.transforms
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon

from oapp_sumo.config.run_folder import Encounter
from oapp_sumo.core.blind_area import points_in_polygon, shadow_polygons
from oapp_sumo.core.frames import Centerline
from oapp_sumo.core.occlusion import box_corners
from oapp_sumo.core.perception import Label
from oapp_sumo.viz.style import (
    BLIND_COLOR,
    EGO_COLOR,
    LABEL_STYLE,
    PATH_COLOR,
    ROAD_COLOR,
    lane_lines,
)

EDGE_LINE = {"color": "#333333", "linewidth": 1.4, "linestyle": "-", "zorder": 2}
"""Style of a road edge in the top-down view."""
MARKING_LINE = {"color": "#888888", "linewidth": 1.0, "linestyle": (0, (6, 6)), "zorder": 2}
"""Style of a lane marking between two lanes in the top-down view."""
FUTURE_LINE = {"color": "#8a3f00", "linestyle": ":", "linewidth": 1.3}
"""Style of a vehicle's future track drawn into a scene."""


@dataclass
class Scene:
    """One instant of a recorded encounter, ready to draw."""

    time_s: float
    ego_box: np.ndarray
    sensor_xy: np.ndarray
    path_xy: np.ndarray
    ids: tuple[str, ...]
    boxes: np.ndarray
    labels: np.ndarray


def scene_at(enc: Encounter, step: int) -> Scene:
    ids, boxes, labels = enc.vehicles(step)
    return Scene(
        float(enc.time_s[step]),
        enc.ego_box[step],
        enc.sensor_xy[step],
        enc.path_xy[step],
        ids,
        boxes,
        labels,
    )


class View:
    """The road frame around the ego: x = s - s_ego (ahead along the road), y = d [m].

    s and d are the Frenet coordinates along lane 0's centre line (d positive to the left),
    so lanes are horizontal bands whatever the road's shape. On a straight road the map is
    rigid and :attr:`rigid` is True; on a curved one it bends shapes slightly (and is only
    meaningful near the road).
    """

    def __init__(self, line: Centerline | None, rigid: bool, s_ego_m: float) -> None:
        self.line = line
        self.rigid = rigid
        self.s_ego_m = s_ego_m

    def xy(self, pts: np.ndarray) -> np.ndarray:
        """World points ``(..., 2)`` [m] in the view."""
        p = np.asarray(pts, float)
        if self.line is None:
            return p - np.array([self.s_ego_m, 0.0])
        s, d, _ = self.line.to_frenet(p[..., 0], p[..., 1])
        return np.stack([np.asarray(s) - self.s_ego_m, np.asarray(d)], -1)

    def world(self, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
        """View points [m] back in the world frame, ``(..., 2)``."""
        if self.line is None:
            return np.stack(np.broadcast_arrays(x_m + self.s_ego_m, y_m), -1)
        wx, wy, _ = self.line.to_world(np.asarray(x_m) + self.s_ego_m, np.asarray(y_m))
        return np.stack([wx, wy], -1)


def _is_straight(points_xy: np.ndarray) -> bool:
    seg = np.diff(np.asarray(points_xy, float), axis=0)
    if len(seg) < 2:
        return True
    cross = seg[:-1, 0] * seg[1:, 1] - seg[:-1, 1] * seg[1:, 0]
    scale = np.hypot(seg[:-1, 0], seg[:-1, 1]) * np.hypot(seg[1:, 0], seg[1:, 1])
    return bool(np.all(np.abs(cross) <= 1e-9 * scale))


BLIND_GRID_M = (0.4, 0.08)
"""Raster spacing [m] (along, across) of the blind area drawn on a curved road."""


class TopDown:
    """Recorded scenes drawn into one axes, in the road frame around the ego (:class:`View`).

    The road, its lanes and the axes do not move (the view follows the ego); :meth:`draw`
    places one scene. On a straight road the shadows are drawn as exact polygons; on a
    curved one the blind area is rasterised on the road (:data:`BLIND_GRID_M`), because the
    road frame bends straight shadow edges. With ``animated`` the scene's artists are left
    out of full redraws, so that an animation can draw them over a saved background.
    """

    def __init__(self, ax: Axes, enc: Encounter, *, animated: bool = False) -> None:
        self.ax = ax
        self.enc = enc
        self.animated = animated
        cl = enc.centerline_xy
        has_line = cl.ndim == 2 and cl.shape[0] >= 2
        self.line = Centerline(cl) if has_line else None
        self.rigid = not has_line or _is_straight(cl)
        d = np.sort(enc.marking_d_m) if enc.marking_d_m.size >= 2 else np.array([-1.75, 8.75])
        self.d_edges_m = (float(d[0]), float(d[-1]))
        ax.set_facecolor("#dfe6d9")  # verge
        ax.grid(False)
        ax.set_autoscale_on(False)
        ax.set_ylim(d[0] - 1.2, d[-1] + 1.2)
        ax.set_xlabel("ahead of the ego, along the road [m]")
        ax.set_ylabel("across the road [m]")
        ax.axhspan(d[0], d[-1], facecolor=ROAD_COLOR, edgecolor="none", zorder=0)
        lane_lines(ax, d, EDGE_LINE, MARKING_LINE)
        self.moving: list[Any] = []

    def view(self, ego_box: np.ndarray) -> View:
        """The road frame with its origin abreast of the ego's box centre."""
        if self.line is None:
            return View(None, True, float(ego_box[0]))
        s_e = float(self.line.to_frenet(float(ego_box[0]), float(ego_box[1]))[0])
        return View(self.line, self.rigid, s_e)

    def _add(self, artist: Any) -> Any:
        artist.set_animated(self.animated)
        self.moving.append(artist)
        return artist

    def _label(self, text: str, corners: np.ndarray) -> None:
        self._add(
            self.ax.annotate(
                text,
                (float(corners[:, 0].mean()), float(corners[:, 1].max())),
                xytext=(0, 2),
                textcoords="offset points",
                ha="center",
                va="bottom",
                fontsize=8,
                zorder=6,
            )
        )

    def _blind_area(self, sc: Scene, view: View) -> None:
        in_range = sc.labels != Label.OUT_OF_RANGE
        shadows = shadow_polygons(sc.sensor_xy, sc.boxes[in_range], self.enc.sensor_range_m)
        if not shadows:
            return
        ax = self.ax
        lo, hi = self.d_edges_m
        if view.rigid:
            # Opaque, so overlaps do not darken; clipped to the road surface.
            coll = PolyCollection(
                [view.xy(p) for p in shadows], facecolors=BLIND_COLOR, edgecolors="none", zorder=1
            )
            ax.add_collection(coll, autolim=False)
            x0, x1 = ax.get_xlim()
            coll.set_clip_box(
                matplotlib.transforms.TransformedBbox(
                    matplotlib.transforms.Bbox([[x0, lo], [x1, hi]]), ax.transData
                )
            )
            self._add(coll)
            return
        x0, x1 = ax.get_xlim()
        gx = np.arange(x0, x1 + BLIND_GRID_M[0], BLIND_GRID_M[0])
        gy = np.arange(lo, hi + 0.5 * BLIND_GRID_M[1], BLIND_GRID_M[1])
        mx, my = np.meshgrid(gx, gy)
        pts = view.world(mx, my).reshape(-1, 2)
        hidden = np.zeros(pts.shape[0], bool)
        for poly in shadows:
            hidden |= points_in_polygon(pts, poly)
        cs = ax.contourf(
            gx, gy, hidden.reshape(mx.shape).astype(float), levels=[0.5, 1.5], colors=[BLIND_COLOR]
        )
        cs.set_zorder(1)
        self._add(cs)

    def draw(
        self, sc: Scene, view: View, *, future_xy: Mapping[str, np.ndarray] | None = None
    ) -> list[Any]:
        """Place one scene (removing the previous one); returns its artists, by z-order."""
        for artist in self.moving:
            artist.remove()
        self.moving = []
        ax = self.ax
        self._blind_area(sc, view)
        x0, x1 = ax.get_xlim()
        for vid, box, lab in zip(sc.ids, sc.boxes, sc.labels, strict=True):
            st = {k: v for k, v in LABEL_STYLE[int(lab)].items() if k != "name"}
            corners = view.xy(box_corners(box.reshape(1, 5))[0])
            self._add(ax.add_artist(Polygon(corners, closed=True, linewidth=1.0, zorder=4, **st)))
            if x0 <= corners[:, 0].mean() <= x1:
                self._label(vid, corners)
        for xy in (future_xy or {}).values():
            v = view.xy(xy)
            self._add(ax.plot(v[:, 0], v[:, 1], **FUTURE_LINE)[0])
        ego = view.xy(box_corners(sc.ego_box.reshape(1, 5))[0])
        self._add(
            ax.add_artist(
                Polygon(
                    ego,
                    closed=True,
                    facecolor=EGO_COLOR,
                    edgecolor="#145214",
                    linewidth=1.0,
                    zorder=5,
                )
            )
        )
        self._label("ego", ego)
        p = sc.path_xy[np.all(np.isfinite(sc.path_xy), axis=1)]
        if len(p):
            v = view.xy(p)
            self._add(ax.plot(v[:, 0], v[:, 1], color=PATH_COLOR, linewidth=2.0, zorder=5.5)[0])
        sx, sy = view.xy(sc.sensor_xy)
        self._add(ax.plot([sx], [sy], marker="o", markersize=3, color="black", zorder=6)[0])
        return sorted(self.moving, key=lambda a: a.get_zorder())


def legend_handles(labels_seen: Sequence[int] = tuple(LABEL_STYLE)) -> list[Any]:
    handles: list[Any] = [Patch(facecolor=EGO_COLOR, edgecolor="#145214", label="ego")]
    for lab in labels_seen:
        st = LABEL_STYLE[lab]
        handles.append(
            Patch(
                facecolor=st["facecolor"],
                edgecolor=st["edgecolor"],
                hatch=st.get("hatch"),
                label=st["name"],
            )
        )
    handles.append(Patch(facecolor=BLIND_COLOR, edgecolor="none", label="blind area"))
    handles.append(Line2D([], [], color=PATH_COLOR, linewidth=2.0, label="ego's local path"))
    return handles
