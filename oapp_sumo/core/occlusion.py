"""Line-of-sight occlusion of oriented boxes seen from a point sensor.

Frame: a planar world frame in metres; headings in radians, counter-clockwise from +x.
A box is a row ``[x_center_m, y_center_m, length_m, width_m, heading_rad]`` of an
``(N, 5)`` array; the length runs along the heading.

Method (exact up to tangent rays)
---------------------------------
Seen from the sensor point, a convex box that does not contain the sensor covers a closed
angular interval of width below pi, bounded by the rays through its two extreme corners. A
point of the target box is hidden when the segment sensor -> point crosses another box. For
two disjoint convex boxes the nearer one along a ray is the same for every ray through both
(if the order swapped between two rays, the boxes' outlines would cross in between), so
another box either hides the whole common part of the two angular intervals or none of it.
Hence

* the hidden part of a target's angular interval is the union of the intervals of the boxes
  in front of it, clipped to the target's interval;
* the target is *entirely hidden* (``occluded``) iff that union covers the whole interval;
* ``visible_fraction`` is the share of the target's angular extent left uncovered.

"In front" is decided on one ray strictly inside the common interval (the sum of the two
silhouette directions that bound it) by comparing where it enters the two boxes, from
per-box coefficients precomputed once per call. Only pairs whose intervals overlap (the
angular pre-filter, evaluated for all pairs at once) get this test, and each unordered pair
is tested once. The union of hidden intervals is then measured for all targets together with
one sort and one running maximum over the flat list of (target, interval) entries. There is
no Python loop over boxes or pairs.

The visible fraction is measured in angle as seen from the sensor (the share of the box's
angular extent), not in outline length.

Tolerance: a target counts as entirely hidden when the uncovered part of its angular extent
is at most ``angle_tol_rad`` (default :data:`DEFAULT_ANGLE_TOL_RAD` = 1e-6 rad, about 0.1 mm
at 100 m), so slivers that only a tangent ray could see are treated as hidden. Results can
differ from an exact method only when an extreme corner of the target and a silhouette ray of
an occluder, or two occluders' silhouette rays, are within about that tolerance of each other.

Boxes that contain the sensor point (within :data:`CONTAIN_TOL_M`; normally the ego's own box,
which callers should not pass at all) subtend the whole circle: they are ignored as occluders,
are never reported occluded and have a visible fraction of 1. Boxes that intersect each other
are allowed, but the result is only exact for disjoint boxes: for an intersecting pair the
depth order found on that one ray is used for their whole common interval.

Range and field of view are not part of the line-of-sight test (every box blocks sight,
whether the sensor can detect it or not); :func:`in_sensor_range` tests them separately.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from oapp_sumo.core import kernels
from oapp_sumo.core.checks import check_fields, finite, in_range, nonnegative, positive

__all__ = [
    "CONTAIN_TOL_M",
    "DEFAULT_ANGLE_TOL_RAD",
    "OcclusionResult",
    "SensorParams",
    "box_corners",
    "compute_occlusion",
    "contains_point",
    "in_sensor_range",
    "occluded",
    "sensor_view",
    "two_line_occluded",
    "visible_fraction",
]

TWO_PI = 2.0 * math.pi
DEFAULT_ANGLE_TOL_RAD = 1e-6
"""Default angular tolerance [rad] below which an uncovered sliver counts as hidden."""
CONTAIN_TOL_M = 1e-9
"""Distance [m] within which the sensor counts as inside (or on) a box."""

# Corner offsets in units of (length, width), counter-clockwise:
# front-right, front-left, rear-left, rear-right.
_CORNER_SIGNS = 0.5 * np.array([[1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0]])
# Smallest divisor in the slab test [-]; avoids a division by zero for axis-parallel rays.
_TINY = 1e-200
# Distances [m] are capped here in the range test so that an infinite range stays
# comparable with the huge slab bounds of axis-parallel rays (gap / _TINY).
_FAR_M = 1e150
# Angular slack [rad] on the FOV boundary for the nearest box point.
_FOV_TOL_RAD = 1e-12
# Widening [rad] of the sweep's search windows in _overlap_pairs: far above the rounding of
# mid ± half, so every pair that passes the exact overlap test is a candidate.
_PAIR_SLACK_RAD = 1e-9
# From this many boxes on, the angular overlap test runs on the sweep's candidate pairs
# instead of all N (N - 1) / 2 pairs (measured crossover on road scenes; same result).
_SWEEP_MIN_BOXES = 96


# ----------------------------------------------------------------------------- validation
def _as_boxes(boxes: np.ndarray, name: str = "boxes") -> np.ndarray:
    b = np.asarray(boxes, dtype=float)
    if b.ndim != 2 or b.shape[1] != 5:
        if b.size == 0:
            return np.zeros((0, 5))
        raise ValueError(f"{name} must have shape (N, 5), got {b.shape}")
    if b.shape[0] == 0:
        return b
    # One sum is cheaper than an element-wise check; it is non-finite for any NaN or inf.
    if not math.isfinite(b.sum()) and not np.all(np.isfinite(b)):
        raise ValueError(f"{name} must be finite")
    if b[:, 2:4].min() <= 0.0:
        raise ValueError(f"{name}: length_m and width_m must be > 0")
    return b


def _as_box(box: np.ndarray, name: str) -> np.ndarray:
    b = np.asarray(box, dtype=float)
    if b.shape != (5,):
        raise ValueError(f"{name} must have shape (5,), got {b.shape}")
    return _as_boxes(b[None, :], name)[0]


def _as_point(xy: np.ndarray, name: str = "sensor_xy") -> tuple[float, float]:
    try:
        x, y = xy
        x = float(x)
        y = float(y)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair of numbers (x_m, y_m)") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{name} must be finite")
    return x, y


# ------------------------------------------------------------------------------- geometry
def box_corners(boxes: np.ndarray) -> np.ndarray:
    """Corners ``(N, 4, 2)`` [m] of boxes ``(N, 5)``, counter-clockwise.

    Order per box: front-right, front-left, rear-left, rear-right ("front" along the heading).
    """
    b = _as_boxes(boxes)
    c = np.cos(b[:, 4])[:, None]
    s = np.sin(b[:, 4])[:, None]
    lx = _CORNER_SIGNS[:, 0] * b[:, 2:3]
    ly = _CORNER_SIGNS[:, 1] * b[:, 3:4]
    x = b[:, 0:1] + c * lx - s * ly
    y = b[:, 1:2] + s * lx + c * ly
    return np.stack([x, y], axis=-1)


def contains_point(
    point_xy: np.ndarray, boxes: np.ndarray, tol_m: float = CONTAIN_TOL_M
) -> np.ndarray:
    """``(N,)`` bool: the point lies inside or on box i (boundary widened by ``tol_m`` [m])."""
    px, py = _as_point(point_xy, "point_xy")
    b = _as_boxes(boxes)
    dx = px - b[:, 0]
    dy = py - b[:, 1]
    c = np.cos(b[:, 4])
    s = np.sin(b[:, 4])
    return (np.abs(c * dx + s * dy) <= 0.5 * b[:, 2] + tol_m) & (
        np.abs(c * dy - s * dx) <= 0.5 * b[:, 3] + tol_m
    )


@functools.lru_cache(maxsize=_SWEEP_MIN_BOXES)
def _upper_pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs ``(i, j)`` with ``i < j`` for ``n`` boxes (cached, read-only)."""
    iu, ju = np.triu_indices(n, 1)
    iu.setflags(write=False)
    ju.setflags(write=False)
    return iu, ju


def _sweep_candidates(mid: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs ``(i, j)``, ``i < j``, in row-major order: every pair whose angular
    intervals overlap, and a few more, found by a sweep in O(N log N + pairs).

    The intervals are ``mid ± half`` [rad] on the circle (``mid`` in (-pi, pi], ``half`` <
    pi/2; ``half`` < 0 marks a box that overlaps nothing). Two intervals on the circle
    overlap iff the start of one lies in the other. With the starts taken in [-pi, pi), each
    interval is ``[lo, lo + 2 half]`` on the line, and the start of another in it is that
    start or the start one turn up; so each window (its end widened by :data:`_PAIR_SLACK_RAD`) is
    searched in the sorted starts plus the turned-up copies some window can reach.
    """
    n = mid.shape[0]
    idx = np.flatnonzero(half >= 0.0)
    h = half.take(idx)
    lo = mid.take(idx) - h
    lo = np.where(lo < -math.pi, lo + TWO_PI, lo)
    top = lo + 2.0 * h + _PAIR_SLACK_RAD
    turned = lo + TWO_PI <= (top.max() if top.size else -math.inf)
    starts = np.concatenate([lo, lo[turned] + TWO_PI])
    owner = np.concatenate([idx, idx[turned]])
    order = np.argsort(starts)
    starts = starts.take(order)
    owner = owner.take(order)
    first = np.searchsorted(starts, lo)
    count = np.searchsorted(starts, top, "right") - first
    # Candidate (a, b): a = idx[m] with each of the count[m] starts b in its window.
    a = np.repeat(idx, count)
    b = owner.take(np.arange(a.size) + np.repeat(first - (np.cumsum(count) - count), count))
    key = np.sort(np.minimum(a, b) * n + np.maximum(a, b))
    i = key // n
    j = key - i * n
    keep = i != j  # a box finds itself in its own window
    keep[1:] &= key[1:] != key[:-1]  # and a pair may be found from both of its boxes
    return i[keep], j[keep]


def _overlap_pairs(
    mid: np.ndarray, half: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pairs ``(i, j)``, ``i < j``, whose angular intervals overlap, in row-major order.

    Exactly the pairs of ``min(|d|, 2 pi - |d|) < half_i + half_j`` with
    ``d = mid_j - mid_i`` (intervals as in :func:`_sweep_candidates`), tested on all pairs
    below :data:`_SWEEP_MIN_BOXES` boxes and on the sweep's candidates from there on.

    Returns ``i``, ``j``, ``d`` [rad] (not wrapped), ``half_i``, ``half_j``.
    """
    n = mid.shape[0]
    i, j = _upper_pairs(n) if n < _SWEEP_MIN_BOXES else _sweep_candidates(mid, half)
    d = mid.take(j) - mid.take(i)
    h_i = half.take(i)
    h_j = half.take(j)
    ad = np.abs(d)
    k = np.flatnonzero(np.minimum(ad, TWO_PI - ad) < h_i + h_j)
    return i.take(k), j.take(k), d.take(k), h_i.take(k), h_j.take(k)


@dataclass(frozen=True)
class OcclusionResult:
    """Per-box line-of-sight result of :func:`compute_occlusion`.

    Attributes:
        occluded: ``(N,)`` bool, box entirely hidden by the other boxes.
        visible_fraction: ``(N,)`` float in [0, 1], share of the box's angular extent seen
            from the sensor that no nearer box hides; exactly 0 where ``occluded``.
        contains_sensor: ``(N,)`` bool, box contains the sensor point (ignored as occluder).
    """

    occluded: np.ndarray
    visible_fraction: np.ndarray
    contains_sensor: np.ndarray


def compute_occlusion(
    sensor_xy: np.ndarray,
    boxes: np.ndarray,
    *,
    angle_tol_rad: float = DEFAULT_ANGLE_TOL_RAD,
) -> OcclusionResult:
    """Occlusion flags and visible fractions of all boxes in one vectorised pass.

    Args:
        sensor_xy: sensor point ``(2,)`` [m], world frame.
        boxes: ``(N, 5)`` boxes ``[x_m, y_m, length_m, width_m, heading_rad]``.
        angle_tol_rad: uncovered angle [rad] up to which a box still counts as entirely
            hidden (see the module docstring).

    Returns:
        :class:`OcclusionResult`; see the module docstring for the method.
    """
    sx, sy = _as_point(sensor_xy)
    b = _as_boxes(boxes)
    tol = nonnegative("angle_tol_rad", angle_tol_rad)
    return _occlusion(sx, sy, b, tol)[0]


def _occlusion(
    sx: float, sy: float, b: np.ndarray, tol: float
) -> tuple[OcclusionResult, tuple[np.ndarray, ...] | None]:
    """:func:`compute_occlusion` of validated boxes, and (cos, sin) of their headings and
    their centres relative to the sensor (cx, cy) [m], which :func:`_in_range` takes too
    (None where the kernels are not used)."""
    n = b.shape[0]
    if n == 0:
        return OcclusionResult(np.zeros(0, bool), np.zeros(0), np.zeros(0, bool)), None
    fast = kernels.compiled
    if fast is not None:
        return _occlusion_kernels(fast, sx, sy, np.ascontiguousarray(b), tol)
    return _occlusion_reference(sx, sy, b, tol), None


def _occlusion_kernels(
    fast, sx: float, sy: float, b: np.ndarray, tol: float
) -> tuple[OcclusionResult, tuple[np.ndarray, ...]]:
    """:func:`_occlusion_reference` by ``_kernels.occlusion_rays``, ``occlusion_intervals``
    and ``occlusion_union`` between numpy's trigonometry (each numpy function called once,
    on stacked rows), bit for bit."""
    n = b.shape[0]
    bt = b.T
    cx = bt[0] - sx
    cy = bt[1] - sy
    phi = np.arctan2(cy, cx)
    ang = np.empty((2, n))  # the headings, and the headings relative to the centre directions
    ang[0] = bt[4]
    np.subtract(bt[4], phi, out=ang[1])
    cos2, sin2 = np.cos(ang), np.sin(ang)
    num, den, scratch = np.empty((4, n)), np.empty((4, n)), np.empty((4, n))
    fast.occlusion_rays(num, den, scratch, b, cx, cy, cos2, sin2, _CORNER_SIGNS)
    rel = np.arctan2(num, den)
    per_box, rays = np.empty((11, n)), np.empty((2, n))
    fast.occlusion_intervals(
        per_box, rays, rel, phi, scratch, cos2, sin2, CONTAIN_TOL_M, math.pi, TWO_PI
    )
    np.cos(rays, out=per_box[2:4])
    np.sin(rays, out=per_box[4:6])
    out = np.empty((2, n))
    fast.occlusion_union(out, per_box, TWO_PI, math.pi, tol)
    result = OcclusionResult(out[0] != 0.0, out[1], per_box[6] == 0.0)
    return result, (cos2[0], sin2[0], cx, cy)


def _occlusion_reference(sx: float, sy: float, b: np.ndarray, tol: float) -> OcclusionResult:
    """:func:`compute_occlusion` in numpy (validated boxes, at least one)."""
    # --- per box: pose relative to the sensor and the sensor in the box frame
    bt = b.T
    cx = bt[0] - sx
    cy = bt[1] - sy
    ch = np.cos(bt[4])
    sh = np.sin(bt[4])
    hl = 0.5 * bt[2]
    hw = 0.5 * bt[3]
    ox = -(ch * cx + sh * cy)
    oy = sh * cx - ch * cy
    gx = np.abs(ox) - hl  # > 0: sensor in front of the side facing it, along length
    gy = np.abs(oy) - hw  # same across the width
    valid = (gx > CONTAIN_TOL_M) | (gy > CONTAIN_TOL_M)  # box does not contain the sensor

    # --- angular interval: corner angles relative to the centre direction phi, from the
    # corners in a frame whose +x axis points from the sensor to the centre (corner-major
    # (4, N)). Outside the box the centre direction lies inside the interval, which is
    # narrower than pi, so these never wrap.
    phi = np.arctan2(cy, cx)
    rel_heading = bt[4] - phi
    cr = np.cos(rel_heading)
    sr = np.sin(rel_heading)
    lx = _CORNER_SIGNS[:, 0:1] * bt[2]
    ly = _CORNER_SIGNS[:, 1:2] * bt[3]
    rel = np.arctan2(sr * lx + cr * ly, np.hypot(cx, cy) + cr * lx - sr * ly)
    lo = np.minimum(np.minimum(rel[0], rel[1]), np.minimum(rel[2], rel[3]))
    hi = np.maximum(np.maximum(rel[0], rel[1]), np.maximum(rel[2], rel[3]))
    half = np.where(valid, 0.5 * (hi - lo), -4.0)  # < 0: never overlaps anything
    mid = phi + 0.5 * (hi + lo)
    mid = np.where(mid > math.pi, mid - TWO_PI, np.where(mid <= -math.pi, mid + TWO_PI, mid))
    # Directions of the two silhouette rays (unit vectors).
    a_lo = phi + lo
    a_hi = phi + hi
    lo_x, lo_y, hi_x, hi_y = np.cos(a_lo), np.sin(a_lo), np.cos(a_hi), np.sin(a_hi)

    # --- depth-test coefficients. A ray t*u from the sensor that hits the box enters it
    # through a side facing the sensor; side k (outward normal n_k, sensor at distance
    # g_k > 0 in front of it) is crossed at t_k = 1 / (a_k . u) with a_k = -n_k / g_k, and
    # the entry is max_k t_k = 1 / min_k (a_k . u). A side the sensor is not in front of
    # (g_k <= 0) does not bound the entry: it takes the other side's coefficients.
    kx = -np.copysign(1.0, ox) / np.where(gx > 0.0, gx, 1.0)
    ky = -np.copysign(1.0, oy) / np.where(gy > 0.0, gy, 1.0)
    ax_x, ax_y = kx * ch, kx * sh
    ay_x, ay_y = -ky * sh, ky * ch
    fx = gx > 0.0
    fy = gy > 0.0
    coef = np.array(  # (4, N): rows c0..c3, gathered once per pair side
        [
            np.where(fx, ax_x, ay_x),
            np.where(fx, ax_y, ay_y),
            np.where(fy, ay_x, ax_x),
            np.where(fy, ay_y, ax_y),
        ]
    )

    occ, frac = _hidden_reference(mid, half, lo_x, lo_y, hi_x, hi_y, coef, valid, tol)
    return OcclusionResult(occluded=occ, visible_fraction=frac, contains_sensor=~valid)


def _hidden_reference(
    mid: np.ndarray,
    half: np.ndarray,
    lo_x: np.ndarray,
    lo_y: np.ndarray,
    hi_x: np.ndarray,
    hi_y: np.ndarray,
    coef: np.ndarray,
    valid: np.ndarray,
    tol: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(occluded, visible fraction) of each box from its angular interval ``mid ± half``
    [rad], its silhouette directions (``lo_*``, ``hi_*``), depth-test coefficients ``coef``
    (4, N) and ``valid`` (not containing the sensor): the pairs, depth test and union of
    :func:`compute_occlusion`."""
    n = mid.shape[0]
    # --- angular pre-filter over unordered pairs i < j; d = mid_j - mid_i in (-pi, pi]
    i, j, d, h_i, h_j = _overlap_pairs(mid, half)
    d = np.where(d > math.pi, d - TWO_PI, np.where(d <= -math.pi, d + TWO_PI, d))
    # Common interval [s, e] in i's mid-angle frame, and a ray strictly inside it: the sum
    # of the two silhouette directions that bound it.
    s = d - h_j
    e = d + h_j
    lower_is_j = s > -h_i
    upper_is_j = e < h_i
    s = np.where(lower_is_j, s, -h_i)
    e = np.where(upper_is_j, e, h_i)
    b_lo = np.where(lower_is_j, j, i)
    b_hi = np.where(upper_is_j, j, i)
    ux = lo_x.take(b_lo) + hi_x.take(b_hi)
    uy = lo_y.take(b_lo) + hi_y.take(b_hi)

    # --- depth test: the box with the larger entry coefficient min_k (a_k . u) is nearer.
    c = coef.take(i, axis=1)
    m_i = np.minimum(c[0] * ux + c[1] * uy, c[2] * ux + c[3] * uy)
    c = coef.take(j, axis=1)
    m_j = np.minimum(c[0] * ux + c[1] * uy, c[2] * ux + c[3] * uy)
    i_front = m_i > m_j
    # The common interval hides part of the farther box (the target); shift it to the
    # target's frame (j's frame is i's frame shifted by d).
    target = np.where(i_front, j, i)
    shift = np.where(i_front, d, 0.0) - 4.0 * target

    # --- union length of the hidden intervals per target: sort by (target, start) with
    # the key 4*target + angle (angles lie in (-2, 2)); a running maximum over the flat
    # array then never leaks between targets because later keys are always larger.
    key_s = s - shift
    order = np.argsort(key_s, kind="stable")
    key_s = key_s.take(order)
    key_e = (e - shift).take(order)
    tgt = target.take(order)
    reach = np.empty_like(key_e)
    if reach.size:
        reach[0] = -np.inf
        np.maximum.accumulate(key_e[:-1], out=reach[1:])
    floor = 4.0 * tgt - half.take(tgt)
    contrib = np.maximum(key_e - np.maximum(np.maximum(key_s, reach), floor), 0.0)
    covered = np.bincount(tgt, weights=contrib, minlength=n)

    width = np.where(valid, 2.0 * half, 1.0)
    visible = np.maximum(width - covered, 0.0)
    occ = valid & (visible <= tol)
    frac = np.where(occ, 0.0, np.minimum(visible / width, 1.0))
    return occ, frac


def occluded(
    sensor_xy: np.ndarray, boxes: np.ndarray, *, angle_tol_rad: float = DEFAULT_ANGLE_TOL_RAD
) -> np.ndarray:
    """``(N,)`` bool: box i is entirely hidden from the sensor by the union of the other boxes.

    One occluder or several together. Boxes containing the sensor are never occluded and
    never occlude. See :func:`compute_occlusion` and the module docstring.
    """
    return compute_occlusion(sensor_xy, boxes, angle_tol_rad=angle_tol_rad).occluded


def visible_fraction(
    sensor_xy: np.ndarray, boxes: np.ndarray, *, angle_tol_rad: float = DEFAULT_ANGLE_TOL_RAD
) -> np.ndarray:
    """``(N,)`` float in [0, 1]: share of box i's angular extent not hidden by other boxes.

    1 for an unobstructed box (and for a box containing the sensor), 0 exactly where
    :func:`occluded` is True. See :func:`compute_occlusion`.
    """
    return compute_occlusion(sensor_xy, boxes, angle_tol_rad=angle_tol_rad).visible_fraction


# --------------------------------------------------------------------- the paper's check
def two_line_occluded(
    sensor_xy: np.ndarray, occluder_box: np.ndarray, target_box: np.ndarray
) -> bool:
    """The paper's two-extended-lines occlusion check for one occluder and one target.

    Two lines from the sensor through the occluder's extreme (angular) corners bound the
    occluder's shadow. The target is hidden iff every one of its corners lies between the two
    rays (inclusive) and beyond the occluder, i.e. on the far side of (or on) the line through
    the two extreme corners. For a target that does not intersect the occluder this is exactly
    "entirely behind the occluder". Returns False when either box contains the sensor.
    """
    sx, sy = _as_point(sensor_xy)
    occ = _as_box(occluder_box, "occluder_box")
    tgt = _as_box(target_box, "target_box")
    both = np.stack([occ, tgt])
    if np.any(contains_point((sx, sy), both)):
        return False
    corners = box_corners(both) - np.array([sx, sy])
    oc, tc = corners[0], corners[1]
    cx, cy = occ[0] - sx, occ[1] - sy
    rel = np.arctan2(cx * oc[:, 1] - cy * oc[:, 0], cx * oc[:, 0] + cy * oc[:, 1])
    r1 = oc[int(np.argmin(rel))]  # clockwise-most extreme corner
    r2 = oc[int(np.argmax(rel))]  # counter-clockwise-most extreme corner
    x, y = tc[:, 0], tc[:, 1]
    left_of_r1 = r1[0] * y - r1[1] * x >= 0.0
    right_of_r2 = x * r2[1] - y * r2[0] >= 0.0
    # The sensor (origin) lies strictly left of r1 -> r2; "beyond" is the right side.
    ex, ey = r2[0] - r1[0], r2[1] - r1[1]
    beyond = ex * (y - r1[1]) - ey * (x - r1[0]) <= 0.0
    return bool(np.all(left_of_r1 & right_of_r2 & beyond))


# ---------------------------------------------------------------------- range and FOV
@dataclass(frozen=True)
class SensorParams:
    """Range and field of view of the (single, point) sensor.

    The sensor point and heading are passed by the caller per step; any mounting offset from
    the ego's reference point is the caller's to apply and document.

    Attributes:
        range_m: detection range [m], > 0 (``math.inf`` for unlimited).
        fov_rad: full opening angle of the field of view [rad], in (0, 2*pi], centred on the
            sensor heading; 2*pi is all-round.
    """

    range_m: float = 200.0
    fov_rad: float = TWO_PI

    def __post_init__(self) -> None:
        check_fields(self, positive, ("range_m",), allow_inf=True)
        check_fields(self, in_range, ("fov_rad",), lo=0.0, hi=TWO_PI, lo_open=True)


def in_sensor_range(
    sensor_xy: np.ndarray,
    sensor_heading_rad: float,
    boxes: np.ndarray,
    params: SensorParams,
) -> np.ndarray:
    """``(N,)`` bool: some point of box i is within ``range_m`` and inside the FOV cone.

    Exact: the box intersects the circular sector of radius ``range_m`` and opening
    ``fov_rad`` centred on ``sensor_heading_rad`` (both boundaries inclusive). A box
    containing the sensor is in range. Occlusion is not considered here.

    The nearest point of ``box ∩ cone`` is either the box's nearest point (if it lies in the
    cone) or the entry point of one of the cone's two boundary rays, so both are checked.
    """
    sx, sy = _as_point(sensor_xy)
    heading = finite("sensor_heading_rad", sensor_heading_rad)
    if not isinstance(params, SensorParams):
        raise ValueError("params must be a SensorParams")
    return _in_range(sx, sy, heading, _as_boxes(boxes), params)


def sensor_view(
    sensor_xy: np.ndarray,
    sensor_heading_rad: float,
    boxes: np.ndarray,
    params: SensorParams,
    *,
    angle_tol_rad: float = DEFAULT_ANGLE_TOL_RAD,
) -> tuple[np.ndarray, OcclusionResult]:
    """:func:`in_sensor_range` and :func:`compute_occlusion` of the same boxes, bit for bit
    the two calls: the arguments checked once, the headings' cosines and sines computed once."""
    sx, sy = _as_point(sensor_xy)
    heading = finite("sensor_heading_rad", sensor_heading_rad)
    if not isinstance(params, SensorParams):
        raise ValueError("params must be a SensorParams")
    b = _as_boxes(boxes)
    tol = nonnegative("angle_tol_rad", angle_tol_rad)
    geo, shared = _occlusion(sx, sy, b, tol)
    return _in_range(sx, sy, heading, b, params, shared), geo


def _in_range(
    sx: float,
    sy: float,
    heading: float,
    b: np.ndarray,
    params: SensorParams,
    shared: tuple[np.ndarray, ...] | None = None,
) -> np.ndarray:
    """:func:`in_sensor_range` of validated boxes; ``shared``: (cos, sin) of their headings
    and (cx, cy) as :func:`_occlusion` gives them."""
    if b.shape[0] == 0:
        return np.zeros(0, bool)
    if shared is None:
        ch = np.cos(b[:, 4])
        sh = np.sin(b[:, 4])
        cx = b[:, 0] - sx
        cy = b[:, 1] - sy
    else:
        ch, sh, cx, cy = shared
    hl = 0.5 * b[:, 2]
    hw = 0.5 * b[:, 3]
    ox = -(ch * cx + sh * cy)  # sensor in the box frame
    oy = ch * -cy + sh * cx
    # Nearest box point relative to the sensor, in the box frame.
    nx = np.clip(ox, -hl, hl) - ox
    ny = np.clip(oy, -hw, hw) - oy
    dist = np.hypot(nx, ny)
    ok = dist <= CONTAIN_TOL_M
    if params.fov_rad >= TWO_PI:
        return ok | (dist <= params.range_m)
    half_fov = 0.5 * params.fov_rad
    r_max = min(params.range_m, _FAR_M)
    # Direction of the nearest point in the world frame, relative to the heading.
    wx = ch * nx - sh * ny
    wy = sh * nx + ch * ny
    off = np.abs(np.remainder(np.arctan2(wy, wx) - heading + math.pi, TWO_PI) - math.pi)
    ok |= (off <= half_fov + _FOV_TOL_RAD) & (dist <= r_max)
    # The two boundary rays of the cone, as a (2, 1) column against (N,) boxes: slab test
    # in each box's frame. An axis-parallel ray gets a divisor of _TINY instead of 0, which
    # makes the slab bounds huge with the right signs.
    edges = np.array([[heading - half_fov], [heading + half_fov]])
    ux = np.cos(edges)
    uy = np.sin(edges)
    vx = ch * ux + sh * uy
    vy = ch * uy - sh * ux
    sgx = np.copysign(1.0, vx)
    sgy = np.copysign(1.0, vy)
    avx = np.abs(vx) + _TINY
    avy = np.abs(vy) + _TINY
    oxs = ox * sgx
    oys = oy * sgy
    t_near = np.maximum(np.maximum(-(hl + oxs) / avx, -(hw + oys) / avy), 0.0)
    t_far = np.minimum((hl - oxs) / avx, (hw - oys) / avy)
    ok |= ((t_near <= t_far) & (t_near <= r_max)).any(axis=0)
    return ok
