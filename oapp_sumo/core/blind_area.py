"""The blind area: shadow polygons that vehicles cast as seen from a point sensor.

Pure numpy geometry in the frame of :mod:`oapp_sumo.core.occlusion` (a planar world frame in
metres, headings in radians counter-clockwise from +x, boxes as rows
``[x_center_m, y_center_m, length_m, width_m, heading_rad]``).

Seen from the sensor, a convex box that does not contain the sensor covers an angular
interval narrower than pi, bounded by the rays through its two extreme corners. Its shadow is
the part of that wedge beyond the box: bounded by the box's far side (the corners between
the two extreme ones that face away from the sensor), the two silhouette rays and, at the
sensor range, an arc. A point strictly inside a shadow polygon is hidden from the sensor by
that box (:func:`oapp_sumo.core.occlusion.occluded` agrees for a small box placed there); the
blind area is the union of the polygons.

Used for drawing (figures and animations), not inside the control loop.
"""

from __future__ import annotations

import math

import numpy as np

from oapp_sumo.core.checks import positive
from oapp_sumo.core.occlusion import box_corners, contains_point

__all__ = ["ARC_STEP_RAD", "points_in_polygon", "shadow_polygon", "shadow_polygons"]

ARC_STEP_RAD = math.radians(1.0)
"""Largest angle [rad] between two points of a shadow's far arc."""


def shadow_polygon(sensor_xy: np.ndarray, box: np.ndarray, range_m: float) -> np.ndarray | None:
    """Shadow of one box: a simple polygon ``(K, 2)`` [m], counter-clockwise, or None.

    None when the box contains the sensor or lies entirely beyond ``range_m`` [m] (it then
    hides nothing the sensor could detect). The arc is drawn at ``range_m`` from the sensor,
    or just beyond the box's farthest corner if that is farther (so the polygon stays simple).
    """
    sensor = np.asarray(sensor_xy, dtype=float).reshape(2)
    b = np.asarray(box, dtype=float).reshape(1, 5)
    positive("range_m", range_m)
    if bool(contains_point(sensor, b)[0]):
        return None
    corners = box_corners(b)[0]  # (4, 2), counter-clockwise
    rel = corners - sensor
    dist = np.hypot(rel[:, 0], rel[:, 1])
    centre = b[0, :2] - sensor
    if np.hypot(*centre) - 0.5 * math.hypot(b[0, 2], b[0, 3]) > range_m:
        return None
    # Corner angles relative to the direction of the box centre (never wrap: width < pi).
    phi = math.atan2(centre[1], centre[0])
    ang = np.arctan2(rel[:, 1], rel[:, 0]) - phi
    ang = np.remainder(ang + math.pi, 2.0 * math.pi) - math.pi
    i_lo = int(np.argmin(ang))  # clockwise-most silhouette corner
    i_hi = int(np.argmax(ang))  # counter-clockwise-most silhouette corner
    # Far side: the chain of corners from i_lo to i_hi (counter-clockwise around the box)
    # or the other one, whichever lies beyond the chord i_lo -> i_hi.
    p_lo, p_hi = rel[i_lo], rel[i_hi]
    chord = p_hi - p_lo

    def beyond(p: np.ndarray) -> float:
        # The sensor (origin) is on the left of lo -> hi; "beyond" is the right side.
        return float(chord[0] * (p[1] - p_lo[1]) - chord[1] * (p[0] - p_lo[0]))

    ccw = [(i_lo + k) % 4 for k in range(1, (i_hi - i_lo) % 4)]
    cw = [(i_lo - k) % 4 for k in range(1, (i_lo - i_hi) % 4)]
    far = ccw if ccw and all(beyond(rel[i]) < 0.0 for i in ccw) else cw
    # Ordered counter-clockwise around the shadow: lo corner, out along its ray, the arc
    # from the lo angle to the hi angle, back along the hi ray, then the far side hi -> lo.
    far_side_hi_to_lo = [rel[i] for i in far[::-1]]  # both chains start next to lo
    radius = max(float(range_m), float(dist.max()) * (1.0 + 1e-6) + 1e-3)
    a_lo = phi + float(ang[i_lo])
    a_hi = phi + float(ang[i_hi])
    n_arc = max(2, math.ceil((a_hi - a_lo) / ARC_STEP_RAD) + 1)
    arc = np.linspace(a_lo, a_hi, n_arc)
    arc_pts = radius * np.stack([np.cos(arc), np.sin(arc)], axis=-1)
    pts = [p_lo[None, :], arc_pts, p_hi[None, :]]
    if far_side_hi_to_lo:
        pts.append(np.array(far_side_hi_to_lo))
    return np.concatenate(pts, axis=0) + sensor


def shadow_polygons(sensor_xy: np.ndarray, boxes: np.ndarray, range_m: float) -> list[np.ndarray]:
    """Shadow polygons (each ``(K, 2)`` [m]) of the boxes ``(N, 5)``, within ``range_m`` [m].

    Boxes containing the sensor (the ego's own) and boxes beyond the range cast none, so the
    list may be shorter than N. Their union is the blind area.
    """
    b = np.asarray(boxes, dtype=float)
    if b.size == 0:
        return []
    if b.ndim != 2 or b.shape[1] != 5:
        raise ValueError(f"boxes must have shape (N, 5), got {b.shape}")
    out = []
    for row in b:
        poly = shadow_polygon(sensor_xy, row, range_m)
        if poly is not None:
            out.append(poly)
    return out


def points_in_polygon(points_xy: np.ndarray, polygon_xy: np.ndarray) -> np.ndarray:
    """``(M,)`` bool: each point ``(M, 2)`` [m] lies inside the simple polygon ``(K, 2)``.

    Even-odd ray casting; points exactly on an edge may fall either way.
    """
    p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    v = np.asarray(polygon_xy, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
        raise ValueError(f"polygon_xy must have shape (K, 2) with K >= 3, got {v.shape}")
    x0, y0 = v[:, 0], v[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    px, py = p[:, 0:1], p[:, 1:2]
    straddle = (y0 > py) != (y1 > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
    hits = straddle & (px < x_cross)
    return np.count_nonzero(hits, axis=1) % 2 == 1
