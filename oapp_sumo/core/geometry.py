"""Oriented-box overlap (separating-axis test), for our own collision check.

SUMO's collision check is lane based and misses side overlaps; this one is exact for rectangles.
Boxes are ``[x_center_m, y_center_m, length_m, width_m, heading_rad]`` (heading counter-clockwise
from +x), as in :mod:`oapp_sumo.core.occlusion`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from oapp_sumo.core import kernels


def boxes_overlap(box: ArrayLike, boxes: ArrayLike, margin_m: float = 0.0) -> NDArray[np.bool_]:
    """(N,) True where ``box`` (5,) and ``boxes[i]`` (N, 5) overlap by more than ``margin_m`` [m].

    Separating-axis test over the four edge normals of the two rectangles, vectorised over N;
    the compiled kernel (:mod:`oapp_sumo.core.kernels`) where built, else
    :func:`boxes_overlap_reference`: the same answers (numpy's cos and sin either way).
    """
    a = np.asarray(box, dtype=float)
    b = np.atleast_2d(np.asarray(boxes, dtype=float))
    fast = kernels.compiled
    if fast is None or b.ndim != 2 or b.shape[1] != 5 or a.shape != (5,):
        return boxes_overlap_reference(a, b, margin_m)
    out = np.empty(b.shape[0])
    fast.boxes_overlap(
        out,
        np.ascontiguousarray(b.T),
        np.cos(b[:, 4]),
        np.sin(b[:, 4]),
        *(float(v) for v in a[:4]),
        float(np.cos(a[4])),
        float(np.sin(a[4])),
        float(margin_m),
    )
    return out != 0.0


def boxes_overlap_reference(
    box: ArrayLike, boxes: ArrayLike, margin_m: float = 0.0
) -> NDArray[np.bool_]:
    """:func:`boxes_overlap` in numpy: the definition the compiled kernel reproduces."""
    a = np.asarray(box, dtype=float)
    b = np.atleast_2d(np.asarray(boxes, dtype=float))
    if b.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    # Boxes farther apart than the sum of their circumradii cannot overlap: only the others
    # take the test (same answers; the radii are widened a little against rounding).
    reach = 0.5 * (np.hypot(a[2], a[3]) + np.hypot(b[:, 2], b[:, 3])) * (1.0 + 1e-9) + 1e-9
    reach = reach + max(-margin_m, 0.0)  # a negative margin counts boxes a little apart
    dx = b[:, 0] - a[0]
    dy = b[:, 1] - a[1]
    out = dx * dx + dy * dy <= reach * reach
    near = np.flatnonzero(out)
    if not near.size:
        return out
    dx, dy = dx[near], dy[near]
    ca, sa = np.cos(a[4]), np.sin(a[4])
    cb, sb = np.cos(b[near, 4]), np.sin(b[near, 4])
    half_la, half_wa = 0.5 * a[2], 0.5 * a[3]
    half_lb, half_wb = 0.5 * b[near, 2], 0.5 * b[near, 3]
    apart = np.zeros(near.size, dtype=bool)
    # The axes: a's length and width directions, then b's (per box).
    for ux, uy in ((ca, sa), (-sa, ca), (cb, sb), (-sb, cb)):
        ra = half_la * np.abs(ux * ca + uy * sa) + half_wa * np.abs(ux * -sa + uy * ca)
        rb = half_lb * np.abs(ux * cb + uy * sb) + half_wb * np.abs(ux * -sb + uy * cb)
        apart |= ~(np.abs(ux * dx + uy * dy) < ra + rb - margin_m)
    out[near] = ~apart
    return out
