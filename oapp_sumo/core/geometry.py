"""Oriented-box overlap (separating-axis test), for our own collision check.

SUMO's collision check is lane based and misses side overlaps; this one is exact for rectangles.
Boxes are ``[x_center_m, y_center_m, length_m, width_m, heading_rad]`` (heading counter-clockwise
from +x), as in :mod:`oapp_sumo.core.occlusion`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def boxes_overlap(box: ArrayLike, boxes: ArrayLike, margin_m: float = 0.0) -> NDArray[np.bool_]:
    """(N,) True where ``box`` (5,) and ``boxes[i]`` (N, 5) overlap by more than ``margin_m`` [m].

    Separating-axis test over the four edge normals of the two rectangles, vectorised over N.
    """
    a = np.asarray(box, dtype=float)
    b = np.atleast_2d(np.asarray(boxes, dtype=float))
    if b.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    # Boxes farther apart than the sum of their circumradii cannot overlap: only the others
    # take the test (same answers; the radii are widened a little against rounding).
    reach = 0.5 * (np.hypot(a[2], a[3]) + np.hypot(b[:, 2], b[:, 3])) * (1.0 + 1e-9) + 1e-9
    reach = reach + max(-margin_m, 0.0)  # a negative margin counts boxes a little apart
    gap = b[:, :2] - a[:2]
    near = np.einsum("ij,ij->i", gap, gap) <= reach * reach
    if not near.all():
        out = np.zeros(b.shape[0], dtype=bool)
        if near.any():
            out[near] = boxes_overlap(a, b[near], margin_m)
        return out
    d = b[:, :2] - a[:2]
    ca, sa = np.cos(a[4]), np.sin(a[4])
    cb, sb = np.cos(b[:, 4]), np.sin(b[:, 4])
    # Axes: a's two, then b's two per box; shape (N, 4, 2).
    axes = np.stack(
        [
            np.broadcast_to([ca, sa], (len(b), 2)),
            np.broadcast_to([-sa, ca], (len(b), 2)),
            np.stack([cb, sb], -1),
            np.stack([-sb, cb], -1),
        ],
        axis=1,
    )
    ua = np.array([ca, sa])
    va = np.array([-sa, ca])
    ub = np.stack([cb, sb], -1)[:, None, :]
    vb = np.stack([-sb, cb], -1)[:, None, :]
    ra = 0.5 * a[2] * np.abs(axes @ ua) + 0.5 * a[3] * np.abs(axes @ va)
    rb = 0.5 * b[:, 2:3] * np.abs(np.sum(axes * ub, -1)) + 0.5 * b[:, 3:4] * np.abs(
        np.sum(axes * vb, -1)
    )
    dist = np.abs(np.sum(axes * d[:, None, :], -1))
    return np.all(dist < ra + rb - margin_m, axis=1)
