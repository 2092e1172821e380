"""Tests for oapp_sumo.core.frames: SUMO angle/position conventions and the Centerline."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from oapp_sumo.core.frames import (
    Centerline,
    centre_to_front_bumper,
    cog_to_front_bumper,
    front_bumper_to_centre,
    front_bumper_to_cog,
    sumo_angle_deg_to_yaw_rad,
    wrap_angle_rad,
    yaw_rad_to_sumo_angle_deg,
)

finite = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False, allow_infinity=False)
coords = st.floats(min_value=-5e3, max_value=5e3, allow_nan=False, allow_infinity=False)
yaws = st.floats(min_value=-4 * math.pi, max_value=4 * math.pi, allow_nan=False)


def _circ_deg(a: float, b: float) -> float:
    """Circular difference of two angles in degrees."""
    return abs((a - b + 180.0) % 360.0 - 180.0)


# ----------------------------------------------------------------------------- angles
@pytest.mark.parametrize(
    ("sumo_deg", "yaw"),
    [(90.0, 0.0), (0.0, math.pi / 2), (180.0, -math.pi / 2), (270.0, math.pi), (45.0, math.pi / 4)],
)
def test_known_angles(sumo_deg: float, yaw: float) -> None:
    assert sumo_angle_deg_to_yaw_rad(sumo_deg) == pytest.approx(yaw, abs=1e-12)
    assert yaw_rad_to_sumo_angle_deg(yaw) == pytest.approx(sumo_deg, abs=1e-9)


def test_yaw_to_sumo_handles_values_just_below_zero_degrees() -> None:
    # 90 - degrees(pi/2 + tiny) is a tiny negative number: must map into [0, 360).
    for yaw in (math.pi / 2 + 1e-17, math.pi / 2 + 1e-15, math.pi / 2 - 1e-15, -1.5 * math.pi):
        a = yaw_rad_to_sumo_angle_deg(yaw)
        assert 0.0 <= a < 360.0
    arr = yaw_rad_to_sumo_angle_deg(np.array([math.pi / 2 + 1e-17, 0.0]))
    assert np.all((arr >= 0.0) & (arr < 360.0))


@given(yaws)
def test_wrap_range(angle: float) -> None:
    w = wrap_angle_rad(angle)
    assert -math.pi < w <= math.pi
    assert math.isclose(math.cos(w), math.cos(angle), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(angle), abs_tol=1e-9)


def test_wrap_pi_boundary() -> None:
    assert wrap_angle_rad(math.pi) == math.pi
    assert wrap_angle_rad(-math.pi) == math.pi
    assert np.all(wrap_angle_rad(np.array([-math.pi, math.pi])) == math.pi)


@given(st.floats(min_value=0.0, max_value=360.0, exclude_max=True))
def test_sumo_yaw_sumo_round_trip(angle_deg: float) -> None:
    yaw = sumo_angle_deg_to_yaw_rad(angle_deg)
    assert -math.pi < yaw <= math.pi
    back = yaw_rad_to_sumo_angle_deg(yaw)
    assert 0.0 <= back < 360.0
    assert _circ_deg(back, angle_deg) < 1e-9


@given(yaws)
def test_yaw_sumo_yaw_round_trip(yaw: float) -> None:
    angle = yaw_rad_to_sumo_angle_deg(yaw)
    assert 0.0 <= angle < 360.0
    assert abs(wrap_angle_rad(sumo_angle_deg_to_yaw_rad(angle) - yaw)) < 1e-9


def test_angle_arrays_match_scalars() -> None:
    rng = np.random.default_rng(1)
    deg = rng.uniform(-720.0, 720.0, 200)
    yaw = sumo_angle_deg_to_yaw_rad(deg)
    assert isinstance(yaw, np.ndarray)
    np.testing.assert_allclose(yaw, [sumo_angle_deg_to_yaw_rad(float(a)) for a in deg], atol=1e-12)
    back = yaw_rad_to_sumo_angle_deg(yaw)
    np.testing.assert_allclose(back, [yaw_rad_to_sumo_angle_deg(float(y)) for y in yaw], atol=1e-9)
    assert isinstance(sumo_angle_deg_to_yaw_rad(90.0), float)


# ----------------------------------------------------------------------------- points
def test_front_bumper_to_cog_known_values() -> None:
    # Heading east (SUMO 90°): the CoG is 2.2 m west of the front bumper.
    x, y = front_bumper_to_cog(10.0, 5.0, sumo_angle_deg_to_yaw_rad(90.0), 2.2)
    assert (x, y) == pytest.approx((7.8, 5.0), abs=1e-12)
    # Heading north (SUMO 0°): the CoG is south of the bumper.
    x, y = front_bumper_to_cog(0.0, 10.0, sumo_angle_deg_to_yaw_rad(0.0), 2.2)
    assert (x, y) == pytest.approx((0.0, 7.8), abs=1e-12)
    # A SUMO obstacle's box centre: length/2 behind its front bumper.
    x, y = front_bumper_to_centre(100.0, 0.0, math.pi, 4.0)
    assert (x, y) == pytest.approx((102.0, 0.0), abs=1e-12)


@given(coords, coords, yaws, st.floats(min_value=0.0, max_value=20.0))
def test_bumper_cog_round_trips(x: float, y: float, yaw: float, dist: float) -> None:
    cx, cy = front_bumper_to_cog(x, y, yaw, dist)
    assert math.hypot(cx - x, cy - y) == pytest.approx(dist, abs=1e-9)
    bx, by = cog_to_front_bumper(cx, cy, yaw, dist)
    assert bx == pytest.approx(x, abs=1e-9)
    assert by == pytest.approx(y, abs=1e-9)
    mx, my = front_bumper_to_centre(x, y, yaw, dist)
    fx, fy = centre_to_front_bumper(mx, my, yaw, dist)
    assert (fx, fy) == pytest.approx((x, y), abs=1e-9)


def test_bumper_cog_arrays() -> None:
    rng = np.random.default_rng(2)
    x, y, yaw = rng.normal(size=(3, 50)) * 100.0
    cx, cy = front_bumper_to_cog(x, y, yaw, 2.2)
    assert cx.shape == (50,)
    for i in range(50):
        sx, sy = front_bumper_to_cog(float(x[i]), float(y[i]), float(yaw[i]), 2.2)
        assert (cx[i], cy[i]) == pytest.approx((sx, sy), abs=1e-12)
    bx, by = cog_to_front_bumper(cx, cy, yaw, 2.2)
    np.testing.assert_allclose(bx, x, atol=1e-9)
    np.testing.assert_allclose(by, y, atol=1e-9)
    # per-vehicle lengths as an array
    lengths = rng.uniform(3.0, 15.0, 50)
    mx, my = front_bumper_to_centre(x, y, yaw, lengths)
    np.testing.assert_allclose(np.hypot(mx - x, my - y), lengths / 2, atol=1e-9)


# ----------------------------------------------------------------------------- Centerline
def _straight(heading: float) -> tuple[Centerline, np.ndarray, np.ndarray]:
    s_vtx = np.array([0.0, 3.0, 10.0, 10.5, 40.0, 41.0, 100.0])  # uneven spacing
    origin = np.array([12.0, -7.0])
    t = np.array([math.cos(heading), math.sin(heading)])
    return Centerline(origin + s_vtx[:, None] * t), origin, t


@pytest.mark.parametrize("heading", [0.0, 0.5236, -2.0, math.pi])
def test_centerline_exact_on_straight_line(heading: float) -> None:
    line, origin, t = _straight(heading)
    n = np.array([-t[1], t[0]])
    rng = np.random.default_rng(3)
    s = rng.uniform(-20.0, 120.0, 500)  # includes both straight extensions
    d = rng.uniform(-8.0, 8.0, 500)
    pts = origin + s[:, None] * t + d[:, None] * n
    s_f, d_f, h_f = line.to_frenet(pts[:, 0], pts[:, 1])
    np.testing.assert_allclose(s_f, s, atol=1e-9)
    np.testing.assert_allclose(d_f, d, atol=1e-9)
    np.testing.assert_allclose(wrap_angle_rad(h_f - heading), 0.0, atol=1e-12)
    x_w, y_w, h_w = line.to_world(s, d)
    np.testing.assert_allclose(x_w, pts[:, 0], atol=1e-9)
    np.testing.assert_allclose(y_w, pts[:, 1], atol=1e-9)
    np.testing.assert_allclose(wrap_angle_rad(h_w - heading), 0.0, atol=1e-12)
    np.testing.assert_allclose(line.curvature_at(s), 0.0, atol=1e-12)
    assert line.length_m == pytest.approx(100.0, abs=1e-12)
    for k in range(0, 500, 25):  # scalar path agrees
        sc = line.to_frenet(float(pts[k, 0]), float(pts[k, 1]))
        assert sc == pytest.approx((s[k], d[k], h_f[k]), abs=1e-9)
        assert line.to_world(float(s[k]), float(d[k])) == pytest.approx(
            (x_w[k], y_w[k], h_w[k]), abs=1e-9
        )


@pytest.mark.parametrize(("radius", "spacing", "sign"), [(150.0, 1.0, 1), (60.0, 0.5, -1)])
def test_centerline_accurate_on_densely_sampled_arc(
    radius: float, spacing: float, sign: int
) -> None:
    # Arc starting at the origin heading +x, centre at (0, sign * R); sign -1 turns right.
    arc_len = 0.6 * math.pi * radius
    phi = np.linspace(0.0, arc_len / radius, int(arc_len / spacing) + 1)
    pts = np.column_stack((radius * np.sin(phi), sign * (radius - radius * np.cos(phi))))
    line = Centerline(pts)
    rng = np.random.default_rng(4)
    s = rng.uniform(0.0, arc_len, 2000)
    d = rng.uniform(-6.0, 6.0, 2000)
    ang = s / radius
    r_off = radius - sign * d  # distance from the centre
    x = r_off * np.sin(ang)
    y = sign * (radius - r_off * np.cos(ang))
    s_f, d_f, h_f = line.to_frenet(x, y)
    assert np.max(np.abs(s_f - s)) < 0.01
    assert np.max(np.abs(d_f - d)) < 0.01
    assert np.max(np.abs(wrap_angle_rad(h_f - sign * ang))) < 1e-3
    x_w, y_w, h_w = line.to_world(s, d)
    assert np.max(np.hypot(x_w - x, y_w - y)) < 0.01
    assert np.max(np.abs(wrap_angle_rad(h_w - sign * ang))) < 1e-3
    kappa = line.curvature_at(np.linspace(0.0, arc_len, 50))
    np.testing.assert_allclose(kappa, sign / radius, rtol=1e-6)
    assert isinstance(line.curvature_at(1.0), float)


def _s_curve() -> Centerline:
    x = np.arange(0.0, 400.0, 1.0)
    return Centerline(np.column_stack((x, 20.0 * np.sin(x / 60.0))))  # min radius 180 m


_S_CURVE = _s_curve()


@given(
    st.floats(min_value=-30.0, max_value=430.0),
    st.floats(min_value=-10.0, max_value=10.0),
)
@settings(max_examples=200)
def test_centerline_round_trip(s: float, d: float) -> None:
    line = _S_CURVE
    x, y, h = line.to_world(s, d)
    s2, d2, h2 = line.to_frenet(x, y)
    assert s2 == pytest.approx(s, abs=1e-7)
    assert d2 == pytest.approx(d, abs=1e-7)
    assert abs(wrap_angle_rad(h2 - h)) < 1e-9
    x3, y3, _ = line.to_world(s2, d2)
    assert math.hypot(x3 - x, y3 - y) < 1e-7


def test_centerline_round_trip_vectorised_and_continuous() -> None:
    line = _S_CURVE
    s = np.linspace(-5.0, line.length_m + 5.0, 4001)
    for d in (-8.0, 0.0, 3.5):
        x, y, _ = line.to_world(s, np.full_like(s, d))
        # continuity: neighbouring s map to neighbouring points
        step = np.hypot(np.diff(x), np.diff(y))
        assert np.max(step) < 2.0 * (s[1] - s[0])
        s2, d2, _ = line.to_frenet(x, y)
        np.testing.assert_allclose(s2, s, atol=1e-7)
        np.testing.assert_allclose(d2, d, atol=1e-7)
    grid = np.zeros((3, 4))
    s3, d3, h3 = line.to_frenet(grid, grid)
    assert s3.shape == d3.shape == h3.shape == (3, 4)


def test_centerline_validation() -> None:
    with pytest.raises(ValueError, match="shape"):
        Centerline(np.zeros((1, 2)))
    with pytest.raises(ValueError, match="shape"):
        Centerline(np.zeros((5, 3)))
    with pytest.raises(ValueError, match="finite"):
        Centerline([[0.0, 0.0], [math.nan, 1.0]])
    with pytest.raises(ValueError, match="zero-length"):
        Centerline([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    with pytest.raises(ValueError, match="reverses"):
        Centerline([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])


def test_centerline_points_are_copied() -> None:
    pts = np.array([[0.0, 0.0], [10.0, 0.0]])
    line = Centerline(pts)
    pts[1, 0] = 99.0
    assert line.length_m == 10.0
    assert line.points_xy[1, 0] == 10.0
    assert line.heading_at(5.0) == pytest.approx(0.0)


def _long_winding_line() -> Centerline:
    """5 km, sampled every metre: long enough for the pruned searches of ``to_frenet``."""
    s = np.arange(0.0, 5000.0, 1.0)
    heading = 0.8 * np.sin(s / 300.0) + 0.3 * np.sin(s / 47.0)
    x = np.concatenate(([0.0], np.cumsum(np.cos(heading[:-1]))))
    y = np.concatenate(([0.0], np.cumsum(np.sin(heading[:-1]))))
    return Centerline(np.column_stack((x, y)))


def _probe_points(line: Centerline, rng: np.random.Generator) -> np.ndarray:
    s = rng.uniform(-50.0, line.length_m + 50.0, 1500)
    d = rng.normal(0.0, 8.0, 1500)
    x, y, _ = line.to_world(s, d)
    lo, hi = line.points_xy.min(axis=0) - 100.0, line.points_xy.max(axis=0) + 100.0
    vertices = line.points_xy[rng.integers(0, line.points_xy.shape[0], 100)]
    return np.concatenate([np.column_stack((x, y)), rng.uniform(lo, hi, (400, 2)), vertices])


def test_pruned_projection_is_the_full_search_bit_for_bit(monkeypatch) -> None:
    """The projections that solve only the segments near a point give exactly what solving
    every segment gives: on the road, far from it, beyond both ends and on vertices."""
    from oapp_sumo.core import frames

    line = _long_winding_line()
    pts = _probe_points(line, np.random.default_rng(11))
    full = line._frenet_chunk(pts[:, 0], pts[:, 1])
    pruned = line.to_frenet(pts[:, 0], pts[:, 1])
    for a, b in zip(full, pruned, strict=True):
        np.testing.assert_array_equal(a, b)
    pruned_scalar = [line._frenet_scalar_search(float(x), float(y)) for x, y in pts[::5]]
    monkeypatch.setattr(frames, "_SMALL_SEGMENTS_SCALAR", 10**9)  # search every segment
    full_scalar = [line._frenet_scalar_search(float(x), float(y)) for x, y in pts[::5]]
    assert pruned_scalar == full_scalar


def test_scalar_projection_remembers_only_the_last_point() -> None:
    line = _long_winding_line()
    a = line.to_frenet(1000.0, 20.0)
    assert line.to_frenet(1000.0, 20.0) == a
    b = line.to_frenet(1000.0, 21.0)
    assert b != a
    assert line.to_frenet(1000.0, 20.0) == a
