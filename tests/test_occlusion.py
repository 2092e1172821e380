"""Tests of oapp_sumo.core.occlusion against an independent brute-force ray caster.

The reference below shares no code with the module: it builds box outlines itself, casts
rays from the sensor and intersects each ray with every box edge; a target is visible if the
first hit along at least one ray belongs to it. Rays are cast uniformly over the target's
angular extent and, in addition, just beside every silhouette ray (of the target and of all
other boxes) that falls inside that extent, so every visible gap wider than REF_EPS_RAD is
sampled.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import oapp_sumo.core.occlusion as occ_mod
from oapp_sumo.core.occlusion import (
    OcclusionResult,
    SensorParams,
    box_corners,
    compute_occlusion,
    contains_point,
    in_sensor_range,
    occluded,
    two_line_occluded,
    visible_fraction,
)

REF_EPS_RAD = 1e-7  # offset of the reference's extra rays from each silhouette ray
TANGENT_TOL_RAD = 1e-5  # two critical rays closer than this make a scene near-tangent
N_UNIFORM_RAYS = 64


# ------------------------------------------------------------------ independent reference
def ref_outline(box) -> np.ndarray:
    """Four corners of one box, written out independently of the module."""
    x, y, length, width, heading = (float(v) for v in box)
    fwd = np.array([math.cos(heading), math.sin(heading)]) * length / 2
    left = np.array([-math.sin(heading), math.cos(heading)]) * width / 2
    c = np.array([x, y])
    return np.array([c + fwd + left, c - fwd + left, c - fwd - left, c + fwd - left])


def ref_extent(sensor, box) -> tuple[float, float, float]:
    """(centre direction, lowest, highest corner angle relative to it) [rad]."""
    rel = ref_outline(box) - sensor
    centre = np.asarray(box[:2], float) - sensor
    base = math.atan2(centre[1], centre[0])
    z = (rel[:, 0] + 1j * rel[:, 1]) * complex(math.cos(-base), math.sin(-base))
    ang = np.angle(z)
    return base, float(ang.min()), float(ang.max())


def wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def first_hit_owner(sensor, angles, edges_a, edges_b, owners) -> np.ndarray:
    """For each ray angle, the index of the box whose edge the ray meets first (-1: none)."""
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)[:, None, :]  # (R, 1, 2)
    a = (edges_a - sensor)[None, :, :]  # (1, E, 2)
    ab = (edges_b - edges_a)[None, :, :]

    def cross(p, q):
        return p[..., 0] * q[..., 1] - p[..., 1] * q[..., 0]

    denom = cross(u, ab)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(a, ab) / denom
        lam = cross(a, u) / denom
    hit = (np.abs(denom) > 1e-15) & (t > 0) & (lam >= 0) & (lam <= 1)
    t = np.where(hit, t, np.inf)
    k = np.argmin(t, axis=1)
    return np.where(np.isfinite(t[np.arange(len(angles)), k]), owners[k], -1)


def ref_scene(sensor, boxes):
    """Reference visibility of every box.

    Returns (visible, share, n_inside): whether any ray sees the box first, the share of the
    uniform rays that do, and how many silhouette rays of other boxes cut its extent.
    """
    n = len(boxes)
    outlines = [ref_outline(b) for b in boxes]
    edges_a = np.concatenate([o for o in outlines])
    edges_b = np.concatenate([np.roll(o, -1, axis=0) for o in outlines])
    owners = np.repeat(np.arange(n), 4)
    ext = [ref_extent(sensor, b) for b in boxes]
    sil = np.array([[base + lo, base + hi] for base, lo, hi in ext])  # absolute angles
    visible = np.zeros(n, bool)
    share = np.zeros(n)
    n_inside = np.zeros(n, int)
    for t_idx in range(n):
        base, lo, hi = ext[t_idx]
        uniform = np.linspace(lo, hi, N_UNIFORM_RAYS + 2)[1:-1]
        rel = wrap(sil.ravel() - base)
        inside = rel[(rel > lo) & (rel < hi)]
        n_inside[t_idx] = len(inside)
        extra = np.concatenate([[lo + REF_EPS_RAD, hi - REF_EPS_RAD], inside - REF_EPS_RAD])
        extra = np.concatenate([extra, inside + REF_EPS_RAD])
        extra = extra[(extra > lo) & (extra < hi)]
        owner_u = first_hit_owner(sensor, base + uniform, edges_a, edges_b, owners)
        owner_x = first_hit_owner(sensor, base + extra, edges_a, edges_b, owners)
        visible[t_idx] = np.any(owner_u == t_idx) or np.any(owner_x == t_idx)
        share[t_idx] = np.mean(owner_u == t_idx)
    return visible, share, n_inside


def tangent_margin(sensor, boxes, t_idx) -> float:
    """Smallest angular gap [rad] between a silhouette ray of another box and a silhouette
    ray of the target or of a third box, among rays inside (or at) the target's extent."""
    base, lo, hi = ref_extent(sensor, boxes[t_idx])
    own = [lo, hi]
    others = []
    for k, b in enumerate(boxes):
        if k == t_idx:
            continue
        b_base, b_lo, b_hi = ref_extent(sensor, b)
        for a in (b_base + b_lo, b_base + b_hi):
            r = float(wrap(a - base))
            if lo - TANGENT_TOL_RAD <= r <= hi + TANGENT_TOL_RAD:
                others.append(r)
    best = math.inf
    for i, r in enumerate(others):
        for q in own + others[i + 1 :]:
            best = min(best, abs(r - q))
    return best


# --------------------------------------------------------------------- scene generation
def ref_overlap(b1, b2, gap: float) -> bool:
    """Separating-axis test on the outlines, each box grown by gap/2 on every side."""
    grow = np.array([0, 0, gap, gap, 0])
    p1 = ref_outline(np.asarray(b1) + grow)
    p2 = ref_outline(np.asarray(b2) + grow)
    for poly in (p1, p2):
        for k in range(2):
            edge = poly[k + 1] - poly[k]
            axis = np.array([-edge[1], edge[0]])
            a = p1 @ axis
            b = p2 @ axis
            if a.max() < b.min() or b.max() < a.min():
                return False
    return True


def random_scene(rng: np.random.Generator, n: int, kind: str):
    sensor = np.zeros(2)
    boxes: list[np.ndarray] = []
    tries = 0
    while len(boxes) < n and tries < 5000:
        tries += 1
        truck = rng.uniform() < 0.2
        length = rng.uniform(10, 16) if truck else rng.uniform(3.5, 5.5)
        width = rng.uniform(2.3, 2.6) if truck else rng.uniform(1.6, 2.0)
        if kind == "highway":
            lane = rng.integers(-2, 3)
            xy = (rng.uniform(-120, 120), 3.5 * lane + rng.normal(0, 0.3))
            heading = rng.normal(0, 0.05) + (math.pi if rng.uniform() < 0.1 else 0.0)
        elif kind == "cluster":
            r = rng.uniform(4, 35)
            a = rng.uniform(-math.pi, math.pi)
            xy = (r * math.cos(a), r * math.sin(a))
            heading = rng.uniform(-math.pi, math.pi)
        else:
            xy = tuple(rng.uniform(-70, 70, 2))
            heading = rng.uniform(-math.pi, math.pi)
        box = np.array([xy[0], xy[1], length, width, heading])
        if ref_overlap(box, [0, 0, 0.5, 0.5, 0], 0.5):  # keep clear of the sensor
            continue
        if any(ref_overlap(box, other, 0.05) for other in boxes):
            continue
        boxes.append(box)
    return sensor, np.array(boxes).reshape(-1, 5)


# ----------------------------------------------------------------- reference agreement
def test_occluded_agrees_with_brute_force_ray_casting():
    rng = np.random.default_rng(20240601)
    total = agree = n_occluded = n_union_only = 0
    for scene in range(300):
        kind = ("area", "highway", "cluster")[scene % 3]
        sensor, boxes = random_scene(rng, int(rng.integers(2, 51)), kind)
        got = compute_occlusion(sensor, boxes)
        vis_ref, share_ref, n_inside = ref_scene(sensor, boxes)
        assert np.all((got.visible_fraction >= 0) & (got.visible_fraction <= 1))
        for t in range(len(boxes)):
            total += 1
            n_occluded += bool(got.occluded[t])
            if got.occluded[t] == (not vis_ref[t]):
                agree += 1
            else:
                margin = tangent_margin(sensor, boxes, t)
                assert margin < TANGENT_TOL_RAD, (scene, t, margin)
        # The share of uniform rays that see the target approximates its visible angular
        # fraction; each visibility boundary inside the extent shifts the count by at most
        # one ray.
        err = np.abs(got.visible_fraction - share_ref)
        assert np.all(err <= (n_inside + 2) / N_UNIFORM_RAYS + 1e-9)
        # Count targets that only several occluders together hide (no single one does).
        if scene % 10 == 0:
            for t in np.flatnonzero(got.occluded):
                singles = [occluded(sensor, boxes[[k, t]])[1] for k in range(len(boxes)) if k != t]
                n_union_only += not any(singles)
    assert total > 5000
    assert n_occluded > 0.15 * total  # the scenes do exercise occlusion...
    assert n_union_only >= 10  # ...including occlusion by several boxes together
    assert agree / total >= 0.995, (agree, total)


def test_visible_fraction_matches_dense_rays_on_simple_scenes():
    """One occluder: the uncovered share of dense rays tracks the visible fraction."""
    rng = np.random.default_rng(7)
    for _ in range(40):
        sensor, boxes = random_scene(rng, 2, "cluster")
        got = visible_fraction(sensor, boxes)
        for t in range(2):
            base, lo, hi = ref_extent(sensor, boxes[t])
            angles = base + np.linspace(lo, hi, 2002)[1:-1]
            outlines = [ref_outline(b) for b in boxes]
            ea = np.concatenate(outlines)
            eb = np.concatenate([np.roll(o, -1, axis=0) for o in outlines])
            owner = first_hit_owner(sensor, angles, ea, eb, np.repeat(np.arange(2), 4))
            assert got[t] == pytest.approx(np.mean(owner == t), abs=2e-3)


# ---------------------------------------------------------------------- hand-made cases
CAR = (4.5, 1.8)


def car(x, y, heading=0.0, length=CAR[0], width=CAR[1]):
    return [x, y, length, width, heading]


def test_box_corners_order_and_shape():
    c = box_corners(np.array([car(1.0, 2.0, math.pi / 2, 4.0, 2.0)]))
    assert c.shape == (1, 4, 2)
    # heading +y: front-right is (x + w/2, y + l/2), counter-clockwise after that
    np.testing.assert_allclose(c[0], [[2.0, 4.0], [0.0, 4.0], [0.0, 0.0], [2.0, 0.0]], atol=1e-12)
    area = 0.5 * abs(
        np.sum(c[0, :, 0] * np.roll(c[0, :, 1], -1) - np.roll(c[0, :, 0], -1) * c[0, :, 1])
    )
    assert area == pytest.approx(8.0)
    assert box_corners(np.zeros((0, 5))).shape == (0, 4, 2)


def test_car_fully_behind_another():
    boxes = np.array([car(10, 0), car(20, 0)])
    assert occluded((0, 0), boxes).tolist() == [False, True]
    vf = visible_fraction((0, 0), boxes)
    assert vf.tolist() == [1.0, 0.0]


def test_partially_hidden_car():
    boxes = np.array([car(10, 0), car(20, 1.5)])
    assert occluded((0, 0), boxes).tolist() == [False, False]
    vf = visible_fraction((0, 0), boxes)
    assert vf[0] == 1.0
    assert 0.0 < vf[1] < 1.0


def test_hidden_only_by_two_occluders_together():
    a = car(10, 0.8, 0.0, 4.0, 1.8)  # covers the upper part of the target's extent
    b = car(16, -0.8, 0.0, 4.0, 1.8)  # covers the lower part
    target = car(30, 0)
    boxes = np.array([a, b, target])
    assert occluded((0, 0), boxes).tolist() == [False, False, True]
    assert not occluded((0, 0), np.array([a, target]))[1]
    assert not occluded((0, 0), np.array([b, target]))[1]
    assert not two_line_occluded((0, 0), a, target)
    assert not two_line_occluded((0, 0), b, target)


def test_gap_between_two_occluders_keeps_target_visible():
    # Side by side with a 0.1 m corridor between them: a thin wedge of the target shows.
    a = car(10, 0.95, 0.0, 4.0, 1.8)
    b = car(10, -0.95, 0.0, 4.0, 1.8)
    target = car(30, 0)
    res = compute_occlusion((0, 0), np.array([a, b, target]))
    assert not res.occluded[2]
    expected = 2 * math.atan(0.05 / 12) / (2 * math.atan(0.9 / 27.75))
    assert res.visible_fraction[2] == pytest.approx(expected, rel=1e-9)


def test_nothing_behind_the_sensor_hides_anything_in_front():
    behind = [car(-10, 0), car(-6, 2), car(-30, -1, 0.3, 12, 2.5)]
    front = [car(20, 0), car(40, 3.5), car(15, -3.5)]
    boxes = np.array(behind + front)
    res = compute_occlusion((0, 0), boxes)
    assert not res.occluded[3:].any()
    np.testing.assert_array_equal(res.visible_fraction[[3, 5]], [1.0, 1.0])
    # and what is in front hides nothing behind
    res = compute_occlusion((0, 0), np.array([car(10, 0), car(-20, 0)]))
    assert res.occluded.tolist() == [False, False]
    assert res.visible_fraction.tolist() == [1.0, 1.0]


def test_unobstructed_box_has_visible_fraction_one():
    rng = np.random.default_rng(3)
    for _ in range(50):
        box = np.array(
            [[*rng.uniform(-50, 50, 2), rng.uniform(1, 15), rng.uniform(1, 3), rng.uniform(-4, 4)]]
        )
        if contains_point((0, 0), box)[0]:
            continue
        assert visible_fraction((0, 0), box).tolist() == [1.0]
        assert occluded((0, 0), box).tolist() == [False]


def test_box_containing_the_sensor_is_ignored():
    ego = car(0, 0)
    boxes = np.array([ego, car(10, 0), car(20, 0)])
    res = compute_occlusion((1.0, 0.2), boxes)
    assert res.contains_sensor.tolist() == [True, False, False]
    assert res.occluded.tolist() == [False, False, True]
    assert res.visible_fraction[:2].tolist() == [1.0, 1.0]
    # a huge box around the sensor does not hide anything
    res = compute_occlusion((0, 0), np.array([[0, 0, 100, 100, 0.3], car(20, 0)]))
    assert res.occluded.tolist() == [False, False]


def test_sensor_on_a_box_boundary_counts_as_inside():
    boxes = np.array([car(2.25, 0), car(10, 0)])
    assert compute_occlusion((0, 0), boxes).contains_sensor.tolist() == [True, False]


def test_empty_and_single():
    res = compute_occlusion((0, 0), np.zeros((0, 5)))
    assert isinstance(res, OcclusionResult)
    assert res.occluded.shape == (0,) and res.visible_fraction.shape == (0,)
    assert occluded((0, 0), []).shape == (0,)
    assert occluded((0, 0), np.array([car(5, 5)])).tolist() == [False]


def test_result_does_not_depend_on_box_order():
    rng = np.random.default_rng(11)
    for _ in range(30):
        sensor, boxes = random_scene(rng, 30, "cluster")
        perm = rng.permutation(len(boxes))
        a = compute_occlusion(sensor, boxes)
        b = compute_occlusion(sensor, boxes[perm])
        np.testing.assert_array_equal(a.occluded[perm], b.occluded)
        np.testing.assert_allclose(a.visible_fraction[perm], b.visible_fraction, atol=1e-9)


def test_result_is_invariant_under_rigid_motion():
    rng = np.random.default_rng(12)
    for _ in range(30):
        sensor, boxes = random_scene(rng, 30, "area")
        ang = rng.uniform(-math.pi, math.pi)
        shift = rng.uniform(-1e3, 1e3, 2)
        rot = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
        moved = boxes.copy()
        moved[:, :2] = boxes[:, :2] @ rot.T + shift
        moved[:, 4] = boxes[:, 4] + ang
        a = compute_occlusion(sensor, boxes)
        b = compute_occlusion(rot @ sensor + shift, moved)
        np.testing.assert_allclose(a.visible_fraction, b.visible_fraction, atol=1e-7)
        for t in np.flatnonzero(a.occluded != b.occluded):
            assert tangent_margin(sensor, boxes, t) < TANGENT_TOL_RAD


@settings(max_examples=150, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-60, 60),
            st.floats(-60, 60),
            st.floats(0.5, 15),
            st.floats(0.5, 3),
            st.floats(-7, 7),
        ),
        min_size=1,
        max_size=25,
    ),
    st.tuples(st.floats(-20, 20), st.floats(-20, 20)),
)
def test_visible_fraction_is_a_fraction_even_for_overlapping_boxes(rows, sensor):
    boxes = np.array(rows, dtype=float)
    res = compute_occlusion(sensor, boxes)
    vf = res.visible_fraction
    assert vf.shape == (len(rows),)
    assert np.all(np.isfinite(vf)) and np.all((vf >= 0) & (vf <= 1))
    np.testing.assert_array_equal(res.occluded, (vf == 0) & ~res.contains_sensor)
    assert not np.any(res.occluded & res.contains_sensor)


# ----------------------------------------------------------------- the paper's two lines
def test_two_line_check_agrees_with_occluded_for_single_occluders():
    rng = np.random.default_rng(99)
    compared = hidden = 0
    for _ in range(600):
        sensor, pair = random_scene(rng, 2, ("cluster", "highway", "area")[compared % 3])
        if len(pair) < 2:
            continue
        if tangent_margin(sensor, pair, 1) < 1e-4:
            continue
        occluder, target = pair
        expected = bool(occluded(sensor, pair)[1])
        assert two_line_occluded(sensor, occluder, target) == expected
        compared += 1
        hidden += expected
    # behind-the-occluder targets from a generator biased towards them
    for _ in range(300):
        r = rng.uniform(5, 40)
        a = rng.uniform(-math.pi, math.pi)
        occluder = np.array(
            [r * math.cos(a), r * math.sin(a), rng.uniform(4, 15), 2.5, rng.uniform(-4, 4)]
        )
        k = rng.uniform(1.4, 3.0)
        target = np.array(
            [k * occluder[0], k * occluder[1], rng.uniform(3, 5), 1.8, rng.uniform(-4, 4)]
        )
        pair = np.array([occluder, target])
        if ref_overlap(occluder, target, 0.05) or tangent_margin((0, 0), pair, 1) < 1e-4:
            continue
        expected = bool(occluded((0, 0), pair)[1])
        assert two_line_occluded((0.0, 0.0), occluder, target) == expected
        compared += 1
        hidden += expected
    assert compared > 500
    assert hidden > 100


def test_two_line_check_picks_the_near_corners_of_a_box_below_an_offset_sensor():
    """Sensor at (0, 10), occluder 4 x 2 m centred at (0, 5) (y in [4, 6]) straight below it:
    the extreme corners are the near ones (+-2, 6), 2 m aside over 4 m (the far corners
    (+-2, 4) are only 2 m over 6 m), so the shadow is |x| <= (10 - y) / 2 beyond y = 6. A
    12 m wide target with y in [-6, -4] (|x| <= 6 <= 7) is hidden; 16 m wide (|x| <= 8 > 7
    at y = -4) it is not. The corner angles are measured from the direction to the
    occluder's centre, (0, -5) here."""
    occluder = np.array([0.0, 5.0, 4.0, 2.0, 0.0])
    assert two_line_occluded((0.0, 10.0), occluder, np.array([0.0, -5.0, 12.0, 2.0, 0.0]))
    assert not two_line_occluded((0.0, 10.0), occluder, np.array([0.0, -5.0, 16.0, 2.0, 0.0]))


def test_two_line_check_hand_made():
    assert two_line_occluded((0, 0), car(10, 0), car(20, 0))
    assert not two_line_occluded((0, 0), car(20, 0), car(10, 0))  # target in front
    assert not two_line_occluded((0, 0), car(10, 0), car(20, 1.5))  # partly outside
    assert not two_line_occluded((0, 0), car(10, 0), car(-20, 0))  # opposite side
    assert not two_line_occluded((0, 0), car(0, 0), car(20, 0))  # sensor in the occluder
    # a layout like the paper's Fig. 3: the occluder one lane over, the target farther
    # ahead and farther over, in line with the occluder as seen from the ego
    assert two_line_occluded((10, 0), car(80, 3.5), car(115, 5.25))
    assert not two_line_occluded((10, 0), car(80, 3.5), car(115, 7.0))


# ------------------------------------------------------------------------- range / FOV
def test_in_sensor_range_distance():
    p = SensorParams(range_m=50.0)
    boxes = np.array([car(40, 0), car(53, 0), car(70, 0), car(0, 51.0), [0, 0, 4, 2, 0]])
    # near end of the second car is at 50.75 m: out; 0,51 -> nearest point 50.1 m: out
    assert in_sensor_range((0, 0), 0.0, boxes, p).tolist() == [True, False, False, False, True]
    long_truck = np.array([[60.0, 0.0, 24.0, 2.5, 0.0]])  # centre out, rear end at 48 m
    assert in_sensor_range((0, 0), 0.0, long_truck, p).tolist() == [True]


def test_in_sensor_range_field_of_view():
    p = SensorParams(range_m=100.0, fov_rad=math.pi / 2)  # +-45 deg around the heading
    boxes = np.array(
        [
            car(20, 0),  # ahead
            car(-20, 0),  # behind
            car(20, 22),  # centre at 47.7 deg, front-right corner at 43.5 deg: in
            car(10, 30),  # well outside the cone
            [30.0, 30.8, 2.0, 2.0, 0.0],  # nearest point outside the cone, corner inside
        ]
    )
    assert in_sensor_range((0, 0), 0.0, boxes, p).tolist() == [True, False, True, False, True]
    # heading matters; a box reached only through the cone boundary beyond range is out
    assert in_sensor_range((0, 0), math.pi, boxes, p).tolist()[:2] == [False, True]
    far_edge = np.array([[80.0, 80.0, 2.0, 2.0, 0.0]])  # on the 45 deg ray at ~113 m
    assert not in_sensor_range((0, 0), 0.0, far_edge, p)[0]
    wide = SensorParams(range_m=100.0, fov_rad=1.5 * math.pi)  # non-convex cone
    assert in_sensor_range((0, 0), 0.0, boxes, wide).tolist() == [True, False, True, True, True]


def test_in_sensor_range_cone_edge_touching_a_box_at_one_point_or_at_the_range():
    """Both boundaries are inclusive, also where only the cone's edge ray reaches the box.
    Heading 0.5 rad, FOV 1 rad: the lower edge ray is the +x axis exactly. A square turned
    by 45 deg below that axis touches it with its top corner at (10, 0) only (the ray's
    entry and exit coincide), while the square's nearest point to the sensor is below the
    axis, outside the cone: in range. A long box turned by 45 deg whose upper-left face
    (the line x - y = 10) crosses the axis at (10, 0) is entered by the edge ray at exactly
    the 10 m range; its nearest point (5, -5), 7.07 m away, is outside the cone: in range.
    The boxes are nudged by a few ulps (centre x 4e-14 m, width 1.3e-15 m) so that the
    floating-point slab test lands on the boundary exactly; at 1 mm less reach both are
    out."""
    s2 = math.sqrt(2.0)
    corner = np.array([[10.0 - 4e-14, -s2, 2.0, 2.0, math.pi / 4]])
    assert in_sensor_range((0, 0), 0.5, corner, SensorParams(range_m=20.0, fov_rad=1.0))[0]
    lower = np.array([[10.0 - 4e-14, -s2 - 1e-3, 2.0, 2.0, math.pi / 4]])
    assert not in_sensor_range((0, 0), 0.5, lower, SensorParams(range_m=20.0, fov_rad=1.0))[0]
    face = np.array([[8.0 + s2 / 2, -2.0 - s2 / 2, 8 * s2, 2.0000000000000013, math.pi / 4]])
    assert in_sensor_range((0, 0), 0.5, face, SensorParams(range_m=10.0, fov_rad=1.0))[0]
    assert not in_sensor_range((0, 0), 0.5, face, SensorParams(range_m=9.999, fov_rad=1.0))[0]


def _any_in_sector(r, off, params, extra_m):
    """Any sample point (range r, angle off the heading) in the sector grown by extra_m."""
    slack = extra_m / np.maximum(r, 1e-9)
    return bool(np.any((r <= params.range_m + extra_m) & (off <= params.fov_rad / 2 + slack)))


def test_in_sensor_range_matches_dense_point_sampling():
    rng = np.random.default_rng(5)
    spacing = 0.05
    for _ in range(200):
        params = SensorParams(range_m=rng.uniform(5, 60), fov_rad=rng.uniform(0.2, 2 * math.pi))
        heading = rng.uniform(-4, 4)
        box = np.array(
            [*rng.uniform(-60, 60, 2), rng.uniform(1, 14), rng.uniform(1, 3), rng.uniform(-4, 4)]
        )
        got = bool(in_sensor_range((0, 0), heading, box[None, :], params)[0])
        u, v = np.meshgrid(np.linspace(-0.5, 0.5, 281), np.linspace(-0.5, 0.5, 61))
        ch, sh = math.cos(box[4]), math.sin(box[4])
        lu, lv = u.ravel() * box[2], v.ravel() * box[3]
        x = box[0] + ch * lu - sh * lv
        y = box[1] + sh * lu + ch * lv
        r = np.hypot(x, y)
        off = np.abs(wrap(np.arctan2(y, x) - heading))
        grid = max(box[2] / 280, box[3] / 60) + spacing
        if _any_in_sector(r, off, params, 0.0):
            assert got
        if got:
            assert _any_in_sector(r, off, params, grid)


def test_in_sensor_range_all_round_and_infinite_range():
    boxes = np.array([car(1e5, 0), car(-1e5, 3)])
    assert in_sensor_range((0, 0), 0.0, boxes, SensorParams(range_m=math.inf)).all()
    narrow = SensorParams(range_m=math.inf, fov_rad=0.1)
    assert in_sensor_range((0, 0), 0.0, boxes, narrow).tolist() == [True, False]
    # axis-parallel boundary rays (heading 0, fov pi: rays along +-y) against aligned boxes
    half = SensorParams(range_m=50.0, fov_rad=math.pi)
    side = np.array([[-1.0, 20.0, 1.0, 2.0, 0.0], [-0.4, 20.0, 1.0, 2.0, 0.0]])
    assert in_sensor_range((0, 0), 0.0, side, half).tolist() == [False, True]
    assert in_sensor_range((0, 0), 0.0, np.zeros((0, 5)), half).shape == (0,)


# --------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"range_m": 0.0}, "range_m"),
        ({"range_m": -5.0}, "range_m"),
        ({"range_m": math.nan}, "range_m"),
        ({"range_m": "far"}, "range_m"),
        ({"fov_rad": 0.0}, "fov_rad"),
        ({"fov_rad": -1.0}, "fov_rad"),
        ({"fov_rad": 2 * math.pi + 1e-9}, "fov_rad"),
        ({"fov_rad": math.nan}, "fov_rad"),
        ({"fov_rad": math.inf}, "fov_rad"),
    ],
)
def test_sensor_params_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        SensorParams(**kwargs)


def test_sensor_params_defaults_and_frozen():
    p = SensorParams()
    assert p.range_m == 200.0 and p.fov_rad == pytest.approx(2 * math.pi)
    with pytest.raises(AttributeError):
        p.range_m = 10.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "boxes",
    [
        np.zeros((3, 4)),
        np.zeros(5),
        np.array([[0, 0, 4, 2, math.nan]]),
        np.array([[0, 0, math.inf, 2, 0]]),
        np.array([[0, 0, 0.0, 2, 0]]),
        np.array([[0, 0, 4, -2, 0]]),
    ],
)
def test_invalid_boxes_are_rejected(boxes):
    with pytest.raises(ValueError, match="boxes"):
        compute_occlusion((0, 0), boxes)
    with pytest.raises(ValueError, match="boxes"):
        in_sensor_range((0, 0), 0.0, boxes, SensorParams())


def test_invalid_sensor_and_tolerance_are_rejected():
    boxes = np.array([car(10, 0)])
    for bad in [(math.nan, 0.0), (0.0,), "xy", (0, 0, 0)]:
        with pytest.raises(ValueError, match="sensor_xy"):
            occluded(bad, boxes)
    with pytest.raises(ValueError, match="angle_tol_rad"):
        occluded((0, 0), boxes, angle_tol_rad=-1.0)
    with pytest.raises(ValueError, match="sensor_heading_rad"):
        in_sensor_range((0, 0), math.nan, boxes, SensorParams())
    with pytest.raises(ValueError, match="params"):
        in_sensor_range((0, 0), 0.0, boxes, {"range_m": 5})
    with pytest.raises(ValueError, match="target_box"):
        two_line_occluded((0, 0), car(10, 0), [1, 2, 3])


# ------------------------------------------- gaps found by mutation testing (docs/testing.md)
def test_contains_point_off_the_origin_rotated_and_on_the_boundary():
    """Inside or on the box (boundary widened by tol_m), in the box's own frame."""
    box = np.array([car(10.0, 5.0, 0.0, 4.0, 2.0), car(-3.0, 7.0, math.pi / 2, 4.0, 2.0)])
    assert contains_point((11.9, 5.9), box).tolist() == [True, False]
    assert contains_point((12.0, 5.0), box, tol_m=0.0).tolist() == [True, False]  # front face
    assert contains_point((10.0, 6.0), box, tol_m=0.0).tolist() == [True, False]  # left side
    assert contains_point((12.0 + 2e-9, 5.0), box).tolist() == [False, False]
    assert contains_point((12.0 + 0.5e-9, 5.0), box).tolist() == [True, False]
    assert contains_point((10.0, 6.0 + 0.5e-9), box).tolist() == [True, False]
    assert contains_point((10.0, 6.5), box).tolist() == [False, False]
    assert contains_point((13.0, 5.0), box).tolist() == [False, False]
    # heading +y: length along y, width along x
    assert contains_point((-3.0, 9.0), box, tol_m=0.0).tolist() == [False, True]
    assert contains_point((-2.0, 7.0), box, tol_m=0.0).tolist() == [False, True]
    assert contains_point((-2.5, 5.5), box).tolist() == [False, True]
    assert contains_point((-1.5, 7.0), box).tolist() == [False, False]
    assert contains_point((-3.0, 9.5), box).tolist() == [False, False]


def test_box_corners_of_a_rotated_wide_box():
    """Heading +y, 6 m long and 4 m wide, centred at (10, 5)."""
    c = box_corners(np.array([car(10.0, 5.0, math.pi / 2, 6.0, 4.0)]))[0]
    np.testing.assert_allclose(c, [[12.0, 8.0], [8.0, 8.0], [8.0, 2.0], [12.0, 2.0]], atol=1e-12)


def test_messages_start_with_the_argument_name():
    boxes = np.array([car(10, 0)])
    with pytest.raises(ValueError, match=r"^angle_tol_rad must be finite and >= 0"):
        compute_occlusion((0, 0), boxes, angle_tol_rad=-1.0)
    with pytest.raises(ValueError, match=r"^occluder_box must be finite$"):
        two_line_occluded((0, 0), car(10, math.nan), car(20, 0))
    with pytest.raises(ValueError, match=r"^target_box must be finite$"):
        two_line_occluded((0, 0), car(10, 0), car(math.inf, 0))
    with pytest.raises(ValueError, match=r"^occluder_box must have shape \(5,\)"):
        two_line_occluded((0, 0), [1, 2], car(20, 0))
    with pytest.raises(ValueError, match=r"^sensor_heading_rad must be finite"):
        in_sensor_range((0, 0), math.nan, boxes, SensorParams())
    with pytest.raises(ValueError, match=r"^params must be a SensorParams$"):
        in_sensor_range((0, 0), 0.0, boxes, {"range_m": 5})


def test_empty_scene_gives_typed_empty_arrays():
    r = compute_occlusion((0, 0), np.zeros((0, 5)))
    for a, dtype in ((r.occluded, bool), (r.visible_fraction, float), (r.contains_sensor, bool)):
        assert a.shape == (0,) and a.dtype == dtype
    for fov in (2 * math.pi, 1.0):
        ok = in_sensor_range((0, 0), 0.0, np.zeros((0, 5)), SensorParams(fov_rad=fov))
        assert ok.shape == (0,) and ok.dtype == bool


def test_visible_fraction_uses_the_angle_tolerance():
    """A car whose visible sliver (about 0.02 rad here) is narrower than angle_tol_rad counts
    as hidden: 0. The nearer car spans 2 atan(0.9 / 7.75) = 0.23 rad and stays at 1."""
    boxes = [car(10, 0), car(20, 1.5)]
    assert 0.0 < visible_fraction((0, 0), boxes)[1] < 1.0
    assert visible_fraction((0, 0), boxes, angle_tol_rad=0.05).tolist() == [1.0, 0.0]


def test_box_beside_the_sensor_does_not_contain_it():
    """1.5 m to the left of the sensor, 1.8 m wide: a 0.6 m gap, not a box around the sensor."""
    r = compute_occlusion((0, 0), np.array([car(0, 1.5), car(20, 0)]))
    assert r.contains_sensor.tolist() == [False, False]


def test_near_box_is_in_front_of_a_far_one():
    """The sensor 0.5 m behind the rear of car A: A hides part of car B beyond it, never the
    other way round."""
    boxes = np.array([car(0.5 + 2.25, 0.0), car(12.0, 2.0)])
    r = compute_occlusion((0, 0), boxes)
    assert r.visible_fraction[0] == 1.0
    assert r.visible_fraction[1] < 1.0


@pytest.mark.parametrize("shift", [(0.0, 0.0), (100.0, -50.0), (-7.0, 13.0)])
def test_two_line_check_translated_and_off_axis(shift):
    """The check depends on relative positions only; the diagonal cases have the occluder off
    the sensor's x axis."""
    dx, dy = shift

    def at(box):
        return [box[0] + dx, box[1] + dy, *box[2:]]

    s = (dx, dy)
    assert two_line_occluded(s, at(car(10, 0)), at(car(20, 0)))
    assert not two_line_occluded(s, at(car(10, 0)), at(car(20, 1.5)))
    d = math.pi / 4
    assert two_line_occluded(s, at(car(10, 10, d)), at(car(20, 20, d)))
    assert not two_line_occluded(s, at(car(10, 10, d)), at(car(20, 24, d)))
    assert not two_line_occluded(s, at(car(2.0, 0)), at(car(20, 0)))  # sensor in the occluder


def test_two_line_check_boundaries_are_inclusive_and_exact():
    """Occluder rear corners r1, r2 = (7.75, -0.9), (7.75, 0.9). A target whose rear corners
    are 2 r1 and 2 r2 lies on both rays and is hidden (inclusive); a 0.2 m box 0.2 m in front
    of the occluder's rear face, inside the cone, is not beyond it."""
    occ = car(10, 0)
    assert two_line_occluded((0, 0), occ, car(15.5 + 2.25, 0.0, 0.0, 4.5, 3.6))
    assert not two_line_occluded((0, 0), occ, car(7.75 - 0.2, 0.0, 0.0, 0.2, 0.2))


def test_in_sensor_range_off_the_origin_at_its_exact_limits():
    """Sensor at (100, 50), range 10 m: a box whose nearest point is exactly 10 m ahead or
    10 m to the side is in range (inclusive); 1 cm farther it is not."""
    all_round = SensorParams(range_m=10.0)
    boxes = np.array([car(100 + 12.25, 50), car(100 + 12.26, 50), car(100, 60.9), car(100, 60.91)])
    assert in_sensor_range((100, 50), 0.0, boxes, all_round).tolist() == [True, False, True, False]
    ahead = SensorParams(range_m=10.0, fov_rad=1.0)  # the cone's edges miss the boxes
    assert in_sensor_range((100, 50), 0.0, boxes[:2], ahead).tolist() == [True, False]


def test_cone_edge_crossing_a_box_near_the_sensor():
    """FOV 1 rad ahead: the box [0.4, 0.8] x [0.35, 0.55] has its nearest corner (0.4, 0.35)
    outside the cone (41 deg > 28.6 deg), but the cone's upper edge y = tan(0.5) x crosses it
    about 0.8 m from the sensor: in range."""
    box = np.array([[0.6, 0.45, 0.4, 0.2, 0.0]])
    wide, narrow = SensorParams(50.0, fov_rad=1.0), SensorParams(50.0, fov_rad=0.5)
    assert in_sensor_range((0, 0), 0.0, box, wide).tolist() == [True]
    assert in_sensor_range((0, 0), 0.0, box, narrow).tolist() == [False]


def test_finite_boxes_whose_sum_overflows_are_accepted() -> None:
    """The finiteness check sums the array first and only looks element-wise when the sum is
    not finite: two finite coordinates of 1e308 overflow the sum to inf, yet are valid."""
    with np.errstate(over="ignore"):  # the sum's overflow is the point
        c = box_corners(np.array([[1e308, 1e308, 4.0, 2.0, 0.0]]))
        assert c.shape == (1, 4, 2)
        assert np.all(c == 1e308)  # +-2 m and +-1 m vanish at this magnitude
        with pytest.raises(ValueError, match=r"^boxes must be finite"):
            box_corners(np.array([[1e308, math.inf, 4.0, 2.0, 0.0]]))


def test_bad_sensor_position_is_named_in_the_message() -> None:
    boxes = np.array([car(10.0, 0.0, 0.0)])
    with pytest.raises(ValueError, match=r"^sensor_xy must be a pair of numbers \(x_m, y_m\)"):
        compute_occlusion((1.0, 2.0, 3.0), boxes)
    with pytest.raises(ValueError, match=r"^sensor_xy must be finite"):
        compute_occlusion((math.nan, 0.0), boxes)


def test_contains_point_names_its_point_in_the_message():
    """A bad point is reported as ``point_xy`` (it was reported as ``sensor_xy``)."""
    box = np.array([[0.0, 0.0, 2.0, 1.0, 0.0]])
    with pytest.raises(ValueError, match=r"^point_xy must be a pair of numbers"):
        contains_point((1.0,), box)
    with pytest.raises(ValueError, match=r"^point_xy must be finite$"):
        contains_point((math.nan, 0.0), box)


# ------------------------------------------------ the sweep over angular intervals
def _all_pairs_overlap(mid: np.ndarray, half: np.ndarray) -> list[tuple[int, int]]:
    """The angular pre-filter written out over every pair, in row-major order."""
    out = []
    for i in range(len(mid)):
        for j in range(i + 1, len(mid)):
            ad = abs(mid[j] - mid[i])
            if min(ad, 2 * math.pi - ad) < half[i] + half[j]:
                out.append((i, j))
    return out


def road_scene(rng: np.random.Generator, n: int):
    """``n`` disjoint cars and trucks in five lanes ahead of and behind a sensor near the
    middle lane (so the intervals straddle the wrap at ±pi), without rejection sampling."""
    slots = np.arange(-40, 40) * 14.0
    picked = rng.choice(5 * len(slots), size=n, replace=False)
    lane, slot = np.divmod(picked, len(slots))
    x = slots[slot] + rng.uniform(-1.5, 1.5, n)
    y = (lane - 2) * 3.6 + rng.normal(0.0, 0.2, n)
    truck = rng.uniform(size=n) < 0.2
    boxes = np.column_stack(
        [
            x,
            y,
            np.where(truck, rng.uniform(9.0, 10.0, n), rng.uniform(3.5, 5.5, n)),
            np.where(truck, 2.5, rng.uniform(1.6, 2.0, n)),
            rng.normal(0.0, 0.03, n),
        ]
    )
    keep = np.hypot(x, y) > 6.0  # clear of the sensor
    return np.array([0.3, 0.2]), boxes[keep]


def test_sweep_candidates_hold_every_overlapping_pair_in_row_major_order():
    """On the circle, near the wrap at ±pi, with touching, tiny and ignored (< 0) intervals."""
    rng = np.random.default_rng(31)
    for case in range(300):
        n = int(rng.integers(0, 60))
        mid = rng.uniform(-math.pi, math.pi, n)
        if case % 3 == 0:  # crowd the wrap
            mid = np.where(rng.uniform(size=n) < 0.5, math.pi - mid % 0.3, -math.pi + mid % 0.3)
            mid[mid <= -math.pi] += 2 * math.pi
        half = rng.uniform(0.0, 0.3 if case % 2 else 1.5, n)
        half[rng.uniform(size=n) < 0.1] = -4.0
        half[rng.uniform(size=n) < 0.1] = 1e-12
        if n >= 2 and case % 5 == 0 and half[0] >= 0:  # two intervals that meet end to end
            ad = abs(mid[1] - mid[0])
            touch = min(ad, 2 * math.pi - ad) - half[0]
            if 0 <= touch < 1.5:
                half[1] = touch
        i, j = occ_mod._sweep_candidates(mid, half)
        key = i * max(n, 1) + j
        assert np.all(i < j) and np.all(np.diff(key) > 0)
        want = set(_all_pairs_overlap(mid, half))
        assert want <= set(zip(i.tolist(), j.tolist(), strict=True)), case
        for i2, j2 in set(zip(i.tolist(), j.tolist(), strict=True)) - want:
            # a spare candidate: two intervals that miss each other by the sweep's slack
            ad = abs(mid[j2] - mid[i2])
            assert min(half[i2], half[j2]) >= 0, (case, i2, j2)
            assert min(ad, 2 * math.pi - ad) < half[i2] + half[j2] + 3e-9, (case, i2, j2)


def test_overlap_pairs_are_the_all_pairs_filter_on_both_paths(monkeypatch):
    rng = np.random.default_rng(32)
    for n in (0, 1, 2, 5, 40, 150):
        mid = rng.uniform(-math.pi, math.pi, n)
        half = rng.uniform(0.0, 0.2, n)
        half[::7] = -4.0
        want = _all_pairs_overlap(mid, half)
        for sweep_from in (0, 10**9):
            monkeypatch.setattr(occ_mod, "_SWEEP_MIN_BOXES", sweep_from)
            i, j, d, h_i, h_j = occ_mod._overlap_pairs(mid, half)
            assert list(zip(i.tolist(), j.tolist(), strict=True)) == want
            np.testing.assert_array_equal(d, mid[j] - mid[i])
            np.testing.assert_array_equal(h_i, half[i])
            np.testing.assert_array_equal(h_j, half[j])


def test_sweep_gives_the_all_pairs_result_bit_for_bit(monkeypatch):
    """compute_occlusion is the same with the sweep or the all-pairs filter, on the
    reference test's kinds of scenes and on large ones around the sensor."""
    rng = np.random.default_rng(33)
    scenes = [
        random_scene(rng, int(rng.integers(2, 51)), ("area", "highway", "cluster")[k % 3])
        for k in range(60)
    ]
    scenes += [road_scene(rng, n) for n in (120, 250, 400)]
    for sensor, boxes in scenes:
        results = []
        for sweep_from in (0, 10**9):
            monkeypatch.setattr(occ_mod, "_SWEEP_MIN_BOXES", sweep_from)
            results.append(compute_occlusion(sensor, boxes))
        a, b = results
        np.testing.assert_array_equal(a.occluded, b.occluded)
        np.testing.assert_array_equal(a.visible_fraction, b.visible_fraction)
        np.testing.assert_array_equal(a.contains_sensor, b.contains_sensor)


def test_many_boxes_agree_with_brute_force_ray_casting():
    """Above the sweep's threshold (the default path for > _SWEEP_MIN_BOXES boxes)."""
    rng = np.random.default_rng(34)
    for n in (110, 160):
        sensor, boxes = road_scene(rng, n)
        assert len(boxes) > occ_mod._SWEEP_MIN_BOXES
        got = compute_occlusion(sensor, boxes)
        vis_ref, share_ref, n_inside = ref_scene(sensor, boxes)
        assert got.occluded.sum() > 0.2 * len(boxes)
        for t in np.flatnonzero(got.occluded == vis_ref):
            assert tangent_margin(sensor, boxes, t) < TANGENT_TOL_RAD, (n, t)
        err = np.abs(got.visible_fraction - share_ref)
        assert np.all(err <= (n_inside + 2) / N_UNIFORM_RAYS + 1e-9)


def test_sweep_finds_equal_and_barely_overlapping_intervals():
    """Equal intervals (equal starts), and pairs that overlap or miss by a few ulps."""
    rng = np.random.default_rng(35)
    mids, halves = [], []
    for _ in range(200):
        m0 = rng.uniform(-math.pi, math.pi)
        h0, h1 = rng.uniform(1e-4, 0.5, 2)
        mids += [m0, m0]  # the same interval twice
        halves += [h0, h0]
        m1 = m0 + h0 + h1
        ulps = int(rng.integers(-3, 4))  # a few ulps either way
        for _ in range(abs(ulps)):
            m1 = float(np.nextafter(m1, math.copysign(math.inf, ulps)))
        mids += [m0, (m1 + math.pi) % (2 * math.pi) - math.pi]
        halves += [h0, h1]
    for k in range(0, len(mids), 4):  # one scene per two pairs: few pairs beyond them
        mid, half = np.array(mids[k : k + 4]), np.array(halves[k : k + 4])
        i, j = occ_mod._sweep_candidates(mid, half)
        assert np.all(np.diff(4 * i + j) > 0)  # each pair once (equal starts find each other)
        assert set(_all_pairs_overlap(mid, half)) <= set(
            zip(i.tolist(), j.tolist(), strict=True)
        ), k


def test_box_behind_a_truck_the_sensor_is_less_than_1_m_beside_is_hidden() -> None:
    """A 12 m x 2.5 m truck alongside, its near side 0.9 m to the left of the sensor
    (y in [0.9, 3.4], x in [-6, 6]): it spans atan2(0.9, 6) = 0.149 rad to pi - 0.149 rad.
    A car at (0, 8) (y in [7.1, 8.9]) spans atan2(7.1, 2.25) = 1.264 rad to pi - 1.264 rad,
    inside that and beyond the truck's near side: hidden, in either order; the truck is
    seen whole. (The depth test enters the truck through the side the sensor is 0.9 m in
    front of; treating only sides more than 1 m away as facing it saw the car in front.)"""
    truck, behind = car(0.0, 0.9 + 1.25, 0.0, 12.0, 2.5), car(0.0, 8.0)
    for boxes, t in (([truck, behind], 1), ([behind, truck], 0)):
        r = compute_occlusion((0.0, 0.0), np.array(boxes))
        assert r.occluded.tolist() == [i == t for i in range(2)]
        assert r.visible_fraction[1 - t] == 1.0


def test_car_in_front_of_a_crossing_truck_hides_part_of_it() -> None:
    """A truck crossing ahead, x in [12, 14.5], y in [-6, 6], spans +-atan(6 / 12); a car at
    (9.25, 0), x in [7, 11.5], in front of it spans +-atan(0.9 / 7). The sensor faces the
    truck's long side and the car's rear: the car is nearer (7 m < 12 m on the axis), so the
    truck keeps 1 - atan(0.9 / 7) / atan(0.5) of its extent and the car all of it."""
    truck = car(13.25, 0.0, math.pi / 2, 12.0, 2.5)
    front = car(9.25, 0.0)
    share = 1.0 - math.atan(0.9 / 7.0) / math.atan(0.5)
    for boxes, t in (([truck, front], 0), ([front, truck], 1)):
        r = compute_occlusion((0.0, 0.0), np.array(boxes))
        assert r.occluded.tolist() == [False, False]
        assert r.visible_fraction[t] == pytest.approx(share, rel=1e-12)
        assert r.visible_fraction[1 - t] == 1.0


def test_thin_plate_close_to_the_sensor_hides_a_box_behind_it() -> None:
    """A 0.2 m thick plate 0.3 m ahead (x in [0.3, 0.5], y in [-1, 1]) spans +-atan(1 / 0.3);
    a box at x in [0.6, 0.8], y in [-0.25, 0.25] behind it spans +-atan(0.25 / 0.6): hidden,
    in either order. Both are nearer than 1 m, where the depth coefficients 1 / g of the
    facing sides exceed 1."""
    plate, box = [0.4, 0.0, 0.2, 2.0, 0.0], [0.7, 0.0, 0.2, 0.5, 0.0]
    for boxes, t in (([plate, box], 1), ([box, plate], 0)):
        r = compute_occlusion((0.0, 0.0), np.array(boxes))
        assert r.occluded.tolist() == [i == t for i in range(2)]
        assert r.visible_fraction[1 - t] == 1.0


def test_box_straddling_the_minus_x_direction_hides_a_car_behind_it() -> None:
    """A 10 m x 1 m box centred at (-10, 0) with heading 150 deg runs from about (-5.7, -2.5)
    to (-14.3, 2.5): seen from the origin it spans about pi - 0.17 rad to pi + 0.42 rad, its
    middle direction beyond +pi. A car at (-30, 2) spans pi - 0.104 rad to pi - 0.034 rad, on
    the other side of the -x axis, and lies behind the box (the ray at pi - 0.07 rad crosses
    the box about 11 m out, the car from 27.75 m): hidden, in either order."""
    long_box, behind = car(-10.0, 0.0, 5 * math.pi / 6, 10.0, 1.0), car(-30.0, 2.0)
    for boxes, t in (([long_box, behind], 1), ([behind, long_box], 0)):
        r = compute_occlusion((0.0, 0.0), np.array(boxes))
        assert r.occluded.tolist() == [i == t for i in range(2)]
        assert r.visible_fraction[1 - t] == 1.0


def test_angle_tolerance_is_inclusive() -> None:
    """Uncovered <= angle_tol_rad counts as hidden (the module docstring: "at most"): with a
    tolerance of 0 a car covered whole by a nearer one (uncovered exactly 0) is occluded, a
    partly covered one is not."""
    r = compute_occlusion((0.0, 0.0), np.array([car(20, 0), car(10, 0)]), angle_tol_rad=0.0)
    assert r.occluded.tolist() == [True, False]
    assert r.visible_fraction.tolist() == [0.0, 1.0]
    r = compute_occlusion((0.0, 0.0), np.array([car(20, 1.5), car(10, 0)]), angle_tol_rad=0.0)
    assert r.occluded.tolist() == [False, False]


def test_float32_boxes_are_computed_in_float64() -> None:
    """Boxes of another dtype are converted to float64 first: float32 boxes give, to the bit,
    the result of the same values as float64, and float64 arrays."""
    boxes = np.array([car(10.3, 0.2, 0.1), car(20.7, 1.1, -0.2), car(31.1, -2.3)], np.float32)
    same = boxes.astype(np.float64)
    got, want = compute_occlusion((0.1, 0.2), boxes), compute_occlusion((0.1, 0.2), same)
    assert got.visible_fraction.dtype == np.float64
    assert got.visible_fraction.tolist() == want.visible_fraction.tolist()
    assert 0.0 < want.visible_fraction[1] < 1.0
    corners = box_corners(boxes)
    assert corners.dtype == np.float64
    assert corners.tolist() == box_corners(same).tolist()
