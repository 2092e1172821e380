"""Coordinate frames: the one place where SUMO's conventions are converted.

Conventions
-----------
SUMO (what ``libsumo.vehicle.getPosition``/``getAngle`` report and ``moveToXY`` expects):

* position = centre of the **front bumper**, world frame [m];
* angle = navigation degrees: 0 = north (+y), clockwise, 90 = east (+x) [deg].

This package:

* heading (yaw) in radians, counter-clockwise from +x, wrapped to (-π, π] [rad];
* the bicycle model's reference point is the **centre of gravity** (CoG);
* obstacles (other SUMO vehicles) are boxes whose **centre** lies ``length/2`` behind the
  front bumper along the heading.

All conversions accept Python floats (returning floats, computed with :mod:`math`, which is
fast for the few scalar calls made per simulation step) or numpy arrays (returning arrays,
broadcast element-wise).

:class:`Centerline` is pure geometry for a road reference line given as a polyline: the
map between world (x, y) and Frenet (s, d) coordinates, d positive to the left.
"""

from __future__ import annotations

import functools
import math
from bisect import bisect_right

import numpy as np

from oapp_sumo.core import kernels

__all__ = [
    "Centerline",
    "centre_to_front_bumper",
    "cog_to_front_bumper",
    "front_bumper_to_centre",
    "front_bumper_to_cog",
    "sumo_angle_deg_to_yaw_rad",
    "wrap_angle_rad",
    "yaw_rad_to_sumo_angle_deg",
]

_TWO_PI = 2.0 * math.pi
#: segments per block of the projection's pruning (see :meth:`Centerline.to_frenet`): about
#: sqrt(segments / 2), which balances the bound of every block against the segments solved
_MIN_BLOCK = 16
_MAX_BLOCK = 256
#: relative and absolute [m] slack on the pruning bounds, and the widening [m] of the blocks'
#: rectangles (all far above rounding)
_PRUNE_REL = 1e-9
_PRUNE_ABS_M = 1e-9
_PRUNE_PAD_M = 1e-6
#: lines of at most this many segments are searched whole (cheaper than pruning), by the
#: projection of arrays and of one point
_SMALL_SEGMENTS = 64
_SMALL_SEGMENTS_SCALAR = 4096


def _is_scalar(value: object) -> bool:
    """True for Python ints and floats (numpy float64 is a float subclass)."""
    return isinstance(value, (int, float))


def _rotate(vec: np.ndarray, angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([c * vec[0] - s * vec[1], s * vec[0] + c * vec[1]])


def wrap_angle_rad(angle_rad):
    """Wrap an angle [rad] to the interval (-π, π]."""
    if _is_scalar(angle_rad):
        wrapped = math.pi - (math.pi - angle_rad) % _TWO_PI
        return wrapped + _TWO_PI if wrapped <= -math.pi else wrapped
    a = np.asarray(angle_rad, dtype=float)
    wrapped = math.pi - np.mod(math.pi - a, _TWO_PI)
    return np.where(wrapped <= -math.pi, wrapped + _TWO_PI, wrapped)


def sumo_angle_deg_to_yaw_rad(angle_deg):
    """SUMO navigation angle [deg, 0 = north, clockwise] → yaw [rad, CCW from +x, (-π, π]].

    Known values: 90° → 0, 0° → π/2, 180° → -π/2, 270° → π.
    """
    if _is_scalar(angle_deg):
        return wrap_angle_rad(math.radians(90.0 - angle_deg))
    return wrap_angle_rad(np.radians(90.0 - np.asarray(angle_deg, dtype=float)))


def yaw_rad_to_sumo_angle_deg(yaw_rad):
    """Yaw [rad, CCW from +x] → SUMO navigation angle [deg, 0 = north, clockwise] in [0, 360)."""
    if _is_scalar(yaw_rad):
        angle = (90.0 - math.degrees(yaw_rad)) % 360.0
        return angle - 360.0 if angle >= 360.0 else angle
    angle = np.mod(90.0 - np.degrees(np.asarray(yaw_rad, dtype=float)), 360.0)
    return np.where(angle >= 360.0, angle - 360.0, angle)


def _shift_along_heading(x_m, y_m, yaw_rad, dist_m):
    """Move (x, y) by ``dist_m`` along the heading ``yaw_rad`` (negative: backwards)."""
    if _is_scalar(x_m) and _is_scalar(y_m) and _is_scalar(yaw_rad) and _is_scalar(dist_m):
        return x_m + dist_m * math.cos(yaw_rad), y_m + dist_m * math.sin(yaw_rad)
    yaw = np.asarray(yaw_rad, dtype=float)
    dist = np.asarray(dist_m, dtype=float)
    return (
        np.asarray(x_m, dtype=float) + dist * np.cos(yaw),
        np.asarray(y_m, dtype=float) + dist * np.sin(yaw),
    )


def front_bumper_to_cog(x_fb_m, y_fb_m, yaw_rad, dist_cog_to_front_bumper_m):
    """SUMO front-bumper centre [m] → centre of gravity [m] (world frame).

    ``dist_cog_to_front_bumper_m`` is the distance from the CoG forward to the front bumper
    (``BicycleParams.dist_cog_to_front_bumper_m``); ``yaw_rad`` is our heading, see
    :func:`sumo_angle_deg_to_yaw_rad`.
    """
    neg = (
        -dist_cog_to_front_bumper_m
        if _is_scalar(dist_cog_to_front_bumper_m)
        else -np.asarray(dist_cog_to_front_bumper_m, dtype=float)
    )
    return _shift_along_heading(x_fb_m, y_fb_m, yaw_rad, neg)


def cog_to_front_bumper(x_cog_m, y_cog_m, yaw_rad, dist_cog_to_front_bumper_m):
    """Centre of gravity [m] → SUMO front-bumper centre [m]; inverse of front_bumper_to_cog."""
    return _shift_along_heading(x_cog_m, y_cog_m, yaw_rad, dist_cog_to_front_bumper_m)


def front_bumper_to_centre(x_fb_m, y_fb_m, yaw_rad, length_m):
    """SUMO front-bumper centre [m] → centre of the vehicle's box [m] (length/2 behind)."""
    half = -0.5 * length_m if _is_scalar(length_m) else -0.5 * np.asarray(length_m, dtype=float)
    return _shift_along_heading(x_fb_m, y_fb_m, yaw_rad, half)


def centre_to_front_bumper(x_c_m, y_c_m, yaw_rad, length_m):
    """Centre of the vehicle's box [m] → SUMO front-bumper centre [m] (length/2 ahead)."""
    half = 0.5 * length_m if _is_scalar(length_m) else 0.5 * np.asarray(length_m, dtype=float)
    return _shift_along_heading(x_c_m, y_c_m, yaw_rad, half)


def _at(col: np.ndarray, idx: np.ndarray | slice) -> np.ndarray:
    """``col[idx]`` of a 1-D array: ``take`` for index arrays (cheaper than indexing)."""
    return col[idx] if isinstance(idx, slice) else col.take(idx)


class Centerline:
    """A road reference line given as a polyline, with Frenet coordinates (s, d).

    ``s`` [m] is the arc length along the polyline from its first point, ``d`` [m] the
    signed lateral offset, positive to the left of the direction of travel.

    Geometry. Each vertex ``P_i`` carries a unit normal ``N_i``: inside, the bisector of the
    two adjacent segments' left normals; at the two ends, the end segment's left normal
    turned by half the neighbouring vertex's turn (as if the curvature went on). Along
    segment i, at ``t ∈ [0, 1]``, the base point is ``B(t) = P_i + t (P_{i+1} − P_i)`` and
    the normal is the linear blend ``N(t) = (1 − t) N_i + t N_{i+1}`` (normalised), so

        to_world(s, d) = B(t) + d · N(t)/|N(t)|,   s = s_i + t · |P_{i+1} − P_i|.

    ``to_frenet`` inverts this exactly: on each segment, ``p − B(t) ∥ N(t)`` is a quadratic
    in t; the solution with t ∈ [0, 1] and the smallest |d| wins (the first segment of
    equals). Only segments that can hold it are solved: |d| on a segment is at least the
    distance to it, and that at least the distance to a rectangle around a block of
    consecutive segments, so blocks farther than a known |d| are skipped; the answer is
    bit for bit the one of solving every segment. Because the normals are
    continuous at the vertices, s and d are continuous everywhere near the line, and the
    round trip ``to_frenet(to_world(s, d))`` is exact to rounding.

    Accuracy. A straight polyline gives exact Frenet coordinates. For a polyline sampled on
    a circle of radius R, all blended normals pass through the circle's centre, so d is the
    radial offset up to the chord's sagitta h²/(8R) (h = sample spacing: 1.25 mm for
    h = 1 m, R = 100 m) and s is the arc length up to the chord/arc ratio (relative error
    (h/R)²/24).

    Beyond the ends the line is extended straight, perpendicular to the end normal.
    The heading returned is the direction of ``N(t)`` turned by -90°.
    ``curvature_at`` interpolates, linearly in s, the curvature of the circle through each
    vertex and its two neighbours (exact for a sampled circle, 0 for a straight line);
    the end vertices take their neighbour's value, and s outside [0, length] is clamped.

    Parameters
    ----------
    points_xy:
        (N, 2) array of world coordinates [m], N ≥ 2, consecutive points distinct, no
        reversal (turn of ±180°) between consecutive segments.
    """

    def __init__(self, points_xy) -> None:
        pts = np.array(points_xy, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise ValueError(f"points_xy must have shape (N, 2) with N >= 2, got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("points_xy must be finite")
        seg = np.diff(pts, axis=0)
        seg_len = np.hypot(seg[:, 0], seg[:, 1])
        if np.any(seg_len <= 1e-9):
            bad = int(np.argmax(seg_len <= 1e-9))
            raise ValueError(
                f"points_xy has a zero-length segment between points {bad} and {bad + 1}"
            )
        tangent = seg / seg_len[:, None]
        seg_normal = np.column_stack((-tangent[:, 1], tangent[:, 0]))
        # Signed turning angle at each interior vertex.
        turn = np.arctan2(
            tangent[:-1, 0] * tangent[1:, 1] - tangent[:-1, 1] * tangent[1:, 0],
            np.sum(tangent[:-1] * tangent[1:], axis=1),
        )
        if np.any(np.abs(turn) > math.pi - 1e-6):
            bad = int(np.argmax(np.abs(turn) > math.pi - 1e-6)) + 1
            raise ValueError(f"points_xy reverses direction at point {bad}")
        vtx_normal = np.empty_like(pts)
        if pts.shape[0] > 2:
            bis = seg_normal[:-1] + seg_normal[1:]
            vtx_normal[1:-1] = bis / np.hypot(bis[:, 0], bis[:, 1])[:, None]
            # End normals assume the curvature continues: rotate the end segment's normal
            # by half the neighbouring turn (radial for a sampled circle, plain normal for
            # a straight end).
            vtx_normal[0] = _rotate(seg_normal[0], -0.5 * turn[0])
            vtx_normal[-1] = _rotate(seg_normal[-1], 0.5 * turn[-1])
        else:
            vtx_normal[0] = seg_normal[0]
            vtx_normal[-1] = seg_normal[-1]

        s_vtx = np.concatenate(([0.0], np.cumsum(seg_len)))

        # Menger curvature at interior vertices (curvature of the circle through a vertex
        # and its neighbours): 2 sin(turn) / |P_{i+1} - P_{i-1}|, signed.
        curv = np.zeros(pts.shape[0])
        if pts.shape[0] > 2:
            span = pts[2:] - pts[:-2]
            curv[1:-1] = 2.0 * np.sin(turn) / np.hypot(span[:, 0], span[:, 1])
            curv[0] = curv[1]
            curv[-1] = curv[-2]

        self._pts = pts
        self._seg = seg
        self._seg_len = seg_len
        self._nrm0 = vtx_normal[:-1].copy()
        self._dnrm = vtx_normal[1:] - vtx_normal[:-1]
        self._s_vtx = s_vtx
        self._curv = curv
        self._length = float(s_vtx[-1])
        # Coefficients of the per-segment quadratic that do not depend on the query point
        # (see _solve_segments): A_i = -cross(e_i, dN_i), B0_i = -cross(e_i, N_i).
        self._qa = -(seg[:, 0] * self._dnrm[:, 1] - seg[:, 1] * self._dnrm[:, 0])
        self._qb0 = -(seg[:, 0] * self._nrm0[:, 1] - seg[:, 1] * self._nrm0[:, 0])
        # The same numbers as contiguous columns, for ndarray.take in the array projection
        # (several times cheaper than indexing a column of the (n, 2) arrays).
        self._ptx, self._pty = pts[:, 0].copy(), pts[:, 1].copy()
        self._segx, self._segy = seg[:, 0].copy(), seg[:, 1].copy()
        self._n0x, self._n0y = self._nrm0[:, 0].copy(), self._nrm0[:, 1].copy()
        self._dnx, self._dny = self._dnrm[:, 0].copy(), self._dnrm[:, 1].copy()
        # e_i / |e_i|^2: projection onto a segment, for the scalar fast path.
        self._proj = seg / (seg_len * seg_len)[:, None]
        self._projx, self._projy = self._proj[:, 0].copy(), self._proj[:, 1].copy()
        self._px0, self._py0 = pts[:-1, 0].copy(), pts[:-1, 1].copy()  # segment starts
        # End points, end normals and the tangents of the straight extensions.
        self._ends = (
            (float(pts[0, 0]), float(pts[0, 1]), float(vtx_normal[0, 0]), float(vtx_normal[0, 1])),
            (
                float(pts[-1, 0]),
                float(pts[-1, 1]),
                float(vtx_normal[-1, 0]),
                float(vtx_normal[-1, 1]),
            ),
        )
        self._end_heading = (
            math.atan2(-vtx_normal[0, 0], vtx_normal[0, 1]),
            math.atan2(-vtx_normal[-1, 0], vtx_normal[-1, 1]),
        )
        # Blocks of B consecutive segments, each inside a rectangle aligned with its
        # chord (origin o, unit u along, ranges [u0, u1] x [v0, v1] across, a little
        # widened): a point's distance to any segment of a block is at least its distance
        # to the block's rectangle (segments lie in the convex hull of their ends).
        n_seg = seg.shape[0]
        blk = min(max(round(math.sqrt(n_seg / 2.0)), _MIN_BLOCK), _MAX_BLOCK)
        n_blk = -(-n_seg // blk)
        vidx = np.minimum(np.arange(n_blk)[:, None] * blk + np.arange(blk + 1), n_seg)
        v = pts[vidx]  # (n_blk, B + 1, 2) the vertices of each block's segments
        chord = v[:, -1] - v[:, 0]
        c_len = np.hypot(chord[:, 0], chord[:, 1])
        long = c_len > 1e-6
        ux = np.where(long, chord[:, 0] / np.where(long, c_len, 1.0), 1.0)
        uy = np.where(long, chord[:, 1] / np.where(long, c_len, 1.0), 0.0)
        rx = v[..., 0] - v[:, :1, 0]
        ry = v[..., 1] - v[:, :1, 1]
        along = rx * ux[:, None] + ry * uy[:, None]
        across = ry * ux[:, None] - rx * uy[:, None]
        self._blk_o = v[:, 0].T.copy()  # (2, n_blk)
        self._blk_u = np.stack([ux, uy])
        self._blk_lo = np.stack([along.min(axis=1), across.min(axis=1)]) - _PRUNE_PAD_M
        self._blk_hi = np.stack([along.max(axis=1), across.max(axis=1)]) + _PRUNE_PAD_M
        self._block = blk
        self._blk_seg = np.arange(blk)
        # The last (x, y) -> (s, d, heading) of the scalar path (the runner asks for the
        # ego's new pose after a step and again at the next step).
        self._memo: tuple[float, float, tuple[float, float, float]] | None = None
        # Plain-Python copies for fast scalar calls.
        self._s_list = s_vtx.tolist()
        # (x0, y0, ex, ey, n0x, n0y, dnx, dny, length, A, B0) per segment; tolist gives the
        # same Python floats as float() of each element, in one pass per column.
        self._seg_rows = list(
            zip(
                *(
                    c.tolist()
                    for c in (
                        self._ptx[:-1],
                        self._pty[:-1],
                        self._segx,
                        self._segy,
                        self._n0x,
                        self._n0y,
                        self._dnx,
                        self._dny,
                        seg_len,
                        self._qa,
                        self._qb0,
                    )
                ),
                strict=True,
            )
        )

    @property
    def points_xy(self) -> np.ndarray:
        """The polyline's vertices, (N, 2) [m] (a copy)."""
        return self._pts.copy()

    @property
    def length_m(self) -> float:
        """Total arc length of the polyline [m]."""
        return self._length

    # ------------------------------------------------------------------ world -> Frenet
    def _extensions(self, px, py):
        """Frenet coordinates on the straight extensions (before start, after end).

        Returns (s_start, d_start, s_end, d_end): s_start < 0 and s_end > length mean the
        point lies beyond the respective end.
        """
        (x0, y0, n0x, n0y), (x1, y1, n1x, n1y) = self._ends
        ax, ay = px - x0, py - y0
        bx, by = px - x1, py - y1
        # tangent = (ny, -nx); along = dot(r, tangent), left = dot(r, normal)
        return (
            ax * n0y - ay * n0x,
            ax * n0x + ay * n0y,
            self._length + bx * n1y - by * n1x,
            bx * n1x + by * n1y,
        )

    def _solve_segment(self, i: int, px: float, py: float):
        """(s, d, heading) of a point on segment i, or None outside the segment's fan."""
        x0, y0, ex, ey, n0x, n0y, dnx, dny, seg_len, qa, qb0 = self._seg_rows[i]
        wx, wy = px - x0, py - y0
        qb = wx * dny - wy * dnx + qb0
        qc = wx * n0y - wy * n0x
        disc = qb * qb - 4.0 * qa * qc
        denom = math.sqrt(disc if disc > 0.0 else 0.0) - qb
        if denom <= 0.0:
            return None
        t = 2.0 * qc / denom
        if t < -1e-12 or t > 1.0 + 1e-12:
            return None
        t = min(max(t, 0.0), 1.0)
        nx, ny = n0x + t * dnx, n0y + t * dny
        nlen = math.hypot(nx, ny)
        nx, ny = nx / nlen, ny / nlen
        d = (wx - t * ex) * nx + (wy - t * ey) * ny
        return self._s_list[i] + t * seg_len, d, math.atan2(-nx, ny)

    def _seg_dist2(self, px: float, py: float, idx: np.ndarray | slice) -> np.ndarray:
        """Squared distance [m^2] of one point to the (closed) segments ``idx``."""
        wx = px - _at(self._px0, idx)
        wy = py - _at(self._py0, idx)
        t = np.clip(wx * _at(self._projx, idx) + wy * _at(self._projy, idx), 0.0, 1.0)
        rx = wx - t * _at(self._segx, idx)
        ry = wy - t * _at(self._segy, idx)
        return rx * rx + ry * ry

    def _block_segments(self, blocks: np.ndarray) -> np.ndarray:
        """The segment indices of ``blocks`` (increasing blocks give increasing segments)."""
        idx = (blocks[:, None] * self._block + self._blk_seg[None, :]).ravel()
        return idx[idx < self._seg_len.shape[0]]

    def _block_lb2(self, px, py) -> np.ndarray:
        """Squared distance [m^2] of points (scalars or (n,) arrays) to the blocks'
        rectangles, shape (n_blk,) or (n, n_blk): a lower bound for each segment in them."""
        wx = np.subtract.outer(px, self._blk_o[0])
        wy = np.subtract.outer(py, self._blk_o[1])
        ux, uy = self._blk_u
        along = wx * ux + wy * uy
        across = wy * ux - wx * uy
        lo, hi = self._blk_lo, self._blk_hi
        da = np.maximum(np.maximum(lo[0] - along, along - hi[0]), 0.0)
        dc = np.maximum(np.maximum(lo[1] - across, across - hi[1]), 0.0)
        return da * da + dc * dc

    def _frenet_scalar(self, px: float, py: float):
        """Frenet coordinates of one point (the last point's are remembered).

        |d| on segment i is at least the point's distance to that (closed) segment, so only
        segments closer than the best |d| found so far need solving; and a segment of a
        block is no nearer than the block's circle, so only blocks that near are searched.
        The result is the one of a search over every segment (same candidates, same order).
        """
        memo = self._memo
        if memo is not None and memo[0] == px and memo[1] == py:
            return memo[2]
        res = self._frenet_scalar_search(px, py)
        self._memo = (px, py, res)
        return res

    def _frenet_scalar_search(self, px: float, py: float):
        small = self._seg_len.shape[0] <= _SMALL_SEGMENTS_SCALAR
        if small:
            lb2 = None
            near_d2 = self._seg_dist2(px, py, slice(None))
            k = int(np.argmin(near_d2))
        else:
            # The nearest segment k (the first of equals) is no farther than the nearest
            # one of the block whose rectangle is nearest.
            lb2 = self._block_lb2(px, py)
            first = self._block_segments(np.array([int(np.argmin(lb2))]))
            reach = math.sqrt(float(self._seg_dist2(px, py, first).min()))
            reach = reach * (1.0 + _PRUNE_REL) + _PRUNE_ABS_M
            near = self._block_segments(np.flatnonzero(lb2 <= reach * reach))
            near_d2 = self._seg_dist2(px, py, near)
            k = int(near[int(np.argmin(near_d2))])
        best = None
        best_abs = math.inf
        s_start, d_start, s_end, d_end = self._extensions(px, py)
        if s_start < 0.0:
            best_abs = abs(d_start)
            best = (s_start, d_start, self._end_heading[0])
        if s_end > self._length and abs(d_end) < best_abs:
            best_abs = abs(d_end)
            best = (s_end, d_end, self._end_heading[1])
        solved = set()
        for i in (k, k - 1, k + 1):
            if 0 <= i < len(self._seg_rows):
                solved.add(i)
                res = self._solve_segment(i, px, py)
                if res is not None and abs(res[1]) < best_abs:
                    best_abs = abs(res[1])
                    best = res
        bound = best_abs * best_abs * (1.0 + 1e-9) + 1e-18
        if small:
            hits = np.flatnonzero(near_d2 < bound)
        elif math.isfinite(bound):
            reach = math.sqrt(bound) * (1.0 + _PRUNE_REL) + _PRUNE_ABS_M
            idx = self._block_segments(np.flatnonzero(lb2 <= reach * reach))
            hits = idx[self._seg_dist2(px, py, idx) < bound]
        else:
            hits = np.flatnonzero(self._seg_dist2(px, py, slice(None)) < bound)
        cand = [i for i in hits.tolist() if i not in solved]
        if len(cand) > 64:
            s, d, h = self._frenet_chunk(np.array([px]), np.array([py]))
            return float(s[0]), float(d[0]), float(h[0])
        for i in cand:
            res = self._solve_segment(i, px, py)
            if res is not None and abs(res[1]) < best_abs:
                best_abs = abs(res[1])
                best = res
        if best is None:  # no segment's fan holds the point (far beyond a sharp bend)
            s, d, h = self._frenet_chunk(np.array([px]), np.array([py]))
            return float(s[0]), float(d[0]), float(h[0])
        return best

    def _pair_terms(self, wx: np.ndarray, wy: np.ndarray, seg: np.ndarray | slice):
        """(t, valid, nx, ny, d) of the points (offsets ``wx``, ``wy`` from each segment's
        start) on the segments ``seg``: element-wise, so any subset of the point-segment
        pairs gives the values of the full array."""
        n0x, n0y = _at(self._n0x, seg), _at(self._n0y, seg)
        dnx, dny = _at(self._dnx, seg), _at(self._dny, seg)
        # cross(w - t e, N0 + t dN) = 0  <=>  A t^2 + B t + C = 0
        qa = _at(self._qa, seg)
        qb = (wx * dny - wy * dnx) + _at(self._qb0, seg)
        qc = wx * n0y - wy * n0x
        disc = np.sqrt(np.maximum(qb * qb - 4.0 * qa * qc, 0.0))
        # Stable root near -C/B (B ≈ -|e| < 0): t = 2C / (sqrt(disc) - B).
        denom = disc - qb
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(denom > 0.0, 2.0 * qc / denom, np.inf)
        valid = (t >= -1e-12) & (t <= 1.0 + 1e-12)
        t = np.clip(np.where(valid, t, 0.0), 0.0, 1.0)
        nx = n0x + t * dnx
        ny = n0y + t * dny
        nlen = np.hypot(nx, ny)
        nx = nx / nlen
        ny = ny / nlen
        d = (wx - t * _at(self._segx, seg)) * nx + (wy - t * _at(self._segy, seg)) * ny
        return t, valid, nx, ny, d

    def _frenet_pruned(self, px: np.ndarray, py: np.ndarray):
        """Frenet coordinates for 1-D arrays of points, solving only the segments that can
        hold the answer; bit for bit the result of :meth:`_frenet_chunk`.

        |d| on a segment is at least the point's distance to it, which is at least the
        distance to its block's rectangle. Per point, the block whose rectangle is nearest
        is solved; its smallest |d|, or that of a straight extension the point lies on,
        bounds the answer's. If no other block is within that
        bound, the answer is theirs; else every block within it is solved. The smallest |d|
        wins (the first segment of equals, as ``argmin`` over all segments does); without a
        bound every segment is solved.
        """
        n = px.shape[0]
        n_seg = self._seg_len.shape[0]
        rows = np.arange(n)
        lb2 = self._block_lb2(px, py)  # (n, n_blk)
        seed = np.argmin(lb2, axis=1)[:, None]
        # The last block may be short: its last segment repeats, after its first appearance,
        # so the first of equals is still the lowest segment index.
        seg = np.minimum(seed * self._block + self._blk_seg, n_seg - 1)
        t, valid, nx, ny, d = self._pair_terms(
            px[:, None] - self._ptx.take(seg), py[:, None] - self._pty.take(seg), seg
        )
        score = np.where(valid, np.abs(d), np.inf)
        j = np.argmin(score, axis=1)
        best_abs = score[rows, j]
        idx = seg[rows, j]
        t, nx, ny, d = t[rows, j], nx[rows, j], ny[rows, j], d[rows, j]
        s_start, d_start, s_end, d_end = self._extensions(px, py)
        ub = np.minimum(best_abs, np.where(s_start < 0.0, np.abs(d_start), np.inf))
        ub = np.minimum(ub, np.where(s_end > self._length, np.abs(d_end), np.inf))
        reach = ub * (1.0 + _PRUNE_REL) + _PRUNE_ABS_M
        within = lb2 <= (reach * reach)[:, None]
        within[rows[:, None], seed] = False
        more = np.flatnonzero(within.any(axis=1))
        if more.size:
            within[rows[:, None], seed] = True  # solve the seeds again with the others
            m_best, m_idx, m_t, m_nx, m_ny, m_d = self._solve_blocks(
                px[more], py[more], within[more]
            )
            best_abs[more], idx[more], t[more] = m_best, m_idx, m_t
            nx[more], ny[more], d[more] = m_nx, m_ny, m_d
        s = self._s_vtx[idx] + t * self._seg_len[idx]
        heading = np.arctan2(-nx, ny)
        return self._with_extensions(px, py, best_abs, s, d, heading)

    def _solve_blocks(self, px: np.ndarray, py: np.ndarray, blocks: np.ndarray):
        """(best |d|, segment, t, nx, ny, d) per point over the segments of its blocks
        (``blocks`` (n, n_blk) bool); the first of equals wins. A point without blocks
        gets |d| = inf (an extension nearer than every segment decides)."""
        n = px.shape[0]
        n_seg = self._seg_len.shape[0]
        pt, blk = np.nonzero(blocks)  # by point, then block: segments increase
        seg = (blk[:, None] * self._block + self._blk_seg).ravel()
        pair_pt = np.repeat(pt, self._block)
        if n_seg % self._block:
            keep = seg < n_seg
            seg, pair_pt = seg[keep], pair_pt[keep]
        t, valid, nx, ny, d = self._pair_terms(
            px.take(pair_pt) - self._ptx.take(seg), py.take(pair_pt) - self._pty.take(seg), seg
        )
        score = np.where(valid, np.abs(d), np.inf)
        out = (np.full(n, np.inf), np.zeros(n, np.intp), *(np.zeros(n) for _ in range(4)))
        if not pair_pt.shape[0]:
            return out
        new = np.empty(pair_pt.shape[0], bool)
        new[0] = True
        np.not_equal(pair_pt[1:], pair_pt[:-1], out=new[1:])
        low = np.full(n, np.inf)
        low[pair_pt[new]] = np.minimum.reduceat(score, np.flatnonzero(new))
        hit = np.flatnonzero(score == low[pair_pt])
        hp = pair_pt[hit]
        lead = np.empty(hit.shape[0], bool)
        lead[0] = True
        np.not_equal(hp[1:], hp[:-1], out=lead[1:])
        first = hit[lead]
        at = pair_pt[first]
        for arr, val in zip(out, (score, seg, t, nx, ny, d), strict=True):
            arr[at] = val[first]
        return out

    def _with_extensions(self, px, py, best_abs, s, d_best, heading):
        """The straight extensions where they are nearer than the best segment."""
        s_start, d_start, s_end, d_end = self._extensions(px, py)
        use_start = (s_start < 0.0) & (np.abs(d_start) < best_abs)
        best_abs = np.where(use_start, np.abs(d_start), best_abs)
        use_end = (s_end > self._length) & (np.abs(d_end) < best_abs)
        s = np.where(use_end, s_end, np.where(use_start, s_start, s))
        d_best = np.where(use_end, d_end, np.where(use_start, d_start, d_best))
        h0, h1 = self._end_heading
        heading = np.where(use_end, h1, np.where(use_start, h0, heading))
        return s, d_best, heading

    def _frenet_chunk(self, px: np.ndarray, py: np.ndarray):
        """Frenet coordinates for 1-D arrays of points (broadcast over all segments)."""
        wx = px[:, None] - self._pts[None, :-1, 0]
        wy = py[:, None] - self._pts[None, :-1, 1]
        t, valid, nx, ny, d = self._pair_terms(wx, wy, slice(None))
        score = np.where(valid, np.abs(d), np.inf)
        idx = np.argmin(score, axis=1)
        rows = np.arange(px.shape[0])
        best_abs = score[rows, idx]
        s = self._s_vtx[idx] + t[rows, idx] * self._seg_len[idx]
        d_best = d[rows, idx]
        heading = np.arctan2(-nx[rows, idx], ny[rows, idx])
        return self._with_extensions(px, py, best_abs, s, d_best, heading)

    @functools.cached_property
    def _kernel_tables(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The segment, block and scalar tables of ``_kernels.frenet`` (its enums G_, K_,
        L_), the same numbers as the arrays of the reference."""
        segments = np.stack(
            [
                self._ptx[:-1],
                self._pty[:-1],
                self._n0x,
                self._n0y,
                self._dnx,
                self._dny,
                self._qa,
                self._qb0,
                self._segx,
                self._segy,
                self._s_vtx[:-1],
                self._seg_len,
            ]
        )
        blocks = np.concatenate([self._blk_o, self._blk_u, self._blk_lo, self._blk_hi])
        small = self._seg_len.shape[0] <= _SMALL_SEGMENTS
        scalars = np.array(
            [
                *self._ends[0],
                *self._ends[1],
                self._length,
                1.0 + _PRUNE_REL,
                _PRUNE_ABS_M,
                self._block,
                1.0 if small else 0.0,
            ]
        )
        return segments, blocks, scalars

    def _frenet_kernel(self, px: np.ndarray, py: np.ndarray):
        """:meth:`_frenet_chunk` (lines of at most ``_SMALL_SEGMENTS``) or
        :meth:`_frenet_pruned` by the compiled kernel, bit for bit; the heading with numpy's
        arctan2, as theirs."""
        segments, blocks, scalars = self._kernel_tables
        out = np.empty((5, px.shape[0]))
        kernels.compiled.frenet(
            out,
            np.ascontiguousarray(px),
            np.ascontiguousarray(py),
            segments,
            blocks,
            scalars,
            np.empty(blocks.shape[1]),
        )
        s, d, nx, ny, use = out
        heading = np.arctan2(-nx, ny)
        h0, h1 = self._end_heading
        heading = np.where(use == 2.0, h1, np.where(use == 1.0, h0, heading))
        return s, d, heading

    def to_frenet(self, x_m, y_m):
        """World (x, y) [m] → (s [m], d [m, left +], road heading [rad, CCW from +x]).

        Scalars in, floats out; arrays in, arrays of the broadcast shape out. Points
        before the start (after the end) get s < 0 (s > length) on the straight extension.
        """
        if _is_scalar(x_m) and _is_scalar(y_m):
            return self._frenet_scalar(float(x_m), float(y_m))
        px, py = np.broadcast_arrays(np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float))
        shape = px.shape
        px = px.ravel()
        py = py.ravel()
        if px.shape[0] == 0:
            return (np.zeros(shape),) * 3
        small = self._seg_len.shape[0] <= _SMALL_SEGMENTS
        if kernels.compiled is not None:
            s, d, h = self._frenet_kernel(px, py)
            return s.reshape(shape), d.reshape(shape), h.reshape(shape)
        solve = self._frenet_chunk if small else self._frenet_pruned
        chunk = max(1, 200_000 // (self._seg_len.shape[0] if small else self._blk_u.shape[1]))
        parts = [solve(px[i : i + chunk], py[i : i + chunk]) for i in range(0, px.shape[0], chunk)]
        s, d, h = (np.concatenate([p[j] for p in parts]).reshape(shape) for j in range(3))
        return s, d, h

    # ------------------------------------------------------------------ Frenet -> world
    def _world_scalar(self, s: float, d: float):
        if s < 0.0 or s > self._length:
            end = 0 if s < 0.0 else 1
            bx, by, nx, ny = self._ends[end]
            ds = s if end == 0 else s - self._length
            # along the extension's tangent (ny, -nx), then along the normal
            return bx + ds * ny + d * nx, by - ds * nx + d * ny, math.atan2(-nx, ny)
        i = min(bisect_right(self._s_list, s) - 1, len(self._seg_rows) - 1)
        x0, y0, ex, ey, n0x, n0y, dnx, dny, seg_len, _, _ = self._seg_rows[i]
        t = (s - self._s_list[i]) / seg_len
        nx = n0x + t * dnx
        ny = n0y + t * dny
        nlen = math.hypot(nx, ny)
        nx /= nlen
        ny /= nlen
        return x0 + t * ex + d * nx, y0 + t * ey + d * ny, math.atan2(-nx, ny)

    def to_world(self, s_m, d_m):
        """Frenet (s [m], d [m, left +]) → (x [m], y [m], road heading [rad]).

        Scalars in, floats out; arrays in, arrays of the broadcast shape out. s outside
        [0, length] lies on the straight extensions.
        """
        if _is_scalar(s_m) and _is_scalar(d_m):
            return self._world_scalar(float(s_m), float(d_m))
        s, d = np.broadcast_arrays(np.asarray(s_m, dtype=float), np.asarray(d_m, dtype=float))
        fast = kernels.compiled
        if fast is not None:  # up to the heading's arctan2 by _kernels.to_world, bit for bit
            out = np.empty((4, s.size))
            tables = (self._s_vtx, self._seg_len, self._nrm0, self._dnrm, self._pts, self._seg)
            flat = (np.ascontiguousarray(a).reshape(-1) for a in (s, d))
            fast.to_world(out, *flat, *map(np.ascontiguousarray, tables), self._length)
            heading = np.arctan2(out[2], out[3]).reshape(s.shape)
            x, y = out[0].reshape(s.shape), out[1].reshape(s.shape)
            if s.ndim == 0:  # numpy scalars, as the reference's arithmetic on 0-d arrays
                return x[()], y[()], heading[()]
            return x, y, heading
        n_seg = self._seg_len.shape[0]
        # integers: np.minimum(np.maximum()) is np.clip, without its Python-level overhead
        i = np.minimum(np.maximum(np.searchsorted(self._s_vtx, s, side="right") - 1, 0), n_seg - 1)
        before = s < 0.0
        after = s > self._length
        t = np.where(before, 0.0, np.where(after, 1.0, (s - self._s_vtx[i]) / self._seg_len[i]))
        ext = np.where(before, s, np.where(after, s - self._length, 0.0))
        nx = self._nrm0[i, 0] + t * self._dnrm[i, 0]
        ny = self._nrm0[i, 1] + t * self._dnrm[i, 1]
        nlen = np.hypot(nx, ny)
        nx = nx / nlen
        ny = ny / nlen
        bx = self._pts[i, 0] + t * self._seg[i, 0] + ext * ny
        by = self._pts[i, 1] + t * self._seg[i, 1] - ext * nx
        return bx + d * nx, by + d * ny, np.arctan2(-nx, ny)

    def heading_at(self, s_m):
        """Road heading [rad, CCW from +x] at arc length s [m]."""
        return self.to_world(s_m, 0.0)[2]

    @property
    def curvature_vertices(self) -> tuple[np.ndarray, np.ndarray]:
        """(s [m], curvature [1/m]) at the vertices: what :meth:`curvature_at` interpolates."""
        return self._s_vtx, self._curv

    def curvature_at(self, s_m):
        """Signed curvature [1/m] at arc length s [m] (positive: turning left)."""
        value = np.interp(s_m, self._s_vtx, self._curv)
        return float(value) if _is_scalar(s_m) else value
