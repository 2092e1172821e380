"""Tests for oapp_sumo.core.rss: worked values, validation, side awareness, properties, ad-rss."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from oapp_sumo.core.rss import (
    RSSParams,
    RSSState,
    lateral_safe_distance,
    longitudinal_safe_distance,
    max_safe_speed,
    rss_state,
    safe_distances,
)

speeds = st.floats(0.0, 60.0)
lat_speeds = st.floats(-5.0, 5.0)
# ad-rss rejects subnormal values (also of intermediate squares): round its inputs.
adrss_speeds = speeds.map(lambda v: round(v, 4))
adrss_lat_speeds = lat_speeds.map(lambda v: round(v, 4))


# --- worked values of the equation notes -------------------------------------------------------


@pytest.mark.parametrize(
    ("v_rear", "v_front", "rho", "expected"),
    [(30.0, 27.0, 1.0, 126.469), (30.0, 27.0, 0.5, 95.883), (26.0, 30.0, 1.0, 80.281)],
)
def test_longitudinal_worked_values(v_rear, v_front, rho, expected):
    d = longitudinal_safe_distance(v_rear, v_front, RSSParams(response_time_s=rho))
    assert isinstance(d, float)
    assert d == pytest.approx(expected, abs=1e-3)


@pytest.mark.parametrize(
    ("u1", "u2", "rho", "expected"),
    [(0.0, 1.0, 1.0, 2.225), (0.0, 1.0, 0.5, 1.413), (0.0, 0.0, 1.0, 0.350)],
)
def test_lateral_worked_values(u1, u2, rho, expected):
    d = lateral_safe_distance(u1, u2, RSSParams(response_time_s=rho))
    assert isinstance(d, float)
    assert d == pytest.approx(expected, abs=1e-3)


def test_longitudinal_clipped_at_zero():
    assert longitudinal_safe_distance(0.0, 40.0) == 0.0


def test_lateral_moving_apart_is_margin_only():
    p = RSSParams()
    assert lateral_safe_distance(-3.0, -3.0, p) == pytest.approx(p.lat_margin_m)


def test_broadcasting_shapes():
    d = longitudinal_safe_distance(np.array([10.0, 20.0, 30.0]), np.array([[0.0], [27.0]]))
    assert isinstance(d, np.ndarray)
    assert d.shape == (2, 3)
    assert d[1, 2] == pytest.approx(126.469, abs=1e-3)
    lat = lateral_safe_distance(np.zeros((4, 1)), np.linspace(0, 1, 5))
    assert lat.shape == (4, 5)
    assert lateral_safe_distance([0.0], 1.0).shape == (1,)


# --- validation --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("response_time_s", 0.0),
        ("response_time_s", -1.0),
        ("response_time_s", math.nan),
        ("response_time_s", math.inf),
        ("accel_max_mps2", 0.0),
        ("accel_max_mps2", -3.5),
        ("brake_min_mps2", -4.0),
        ("brake_max_mps2", math.nan),
        ("brake_max_mps2", 3.0),  # < brake_min_mps2 = 4
        ("lat_accel_max_mps2", -math.inf),
        ("lat_brake_min_mps2", 0.0),
        ("lat_margin_m", -0.1),
        ("lat_margin_m", math.nan),
    ],
)
def test_invalid_params_raise_naming_field(field, value):
    with pytest.raises(ValueError, match=field) as excinfo:
        RSSParams(**{field: value})
    assert repr(value) in str(excinfo.value)


def test_zero_margin_allowed_and_params_frozen():
    p = RSSParams(lat_margin_m=0.0)
    with pytest.raises(AttributeError):
        p.response_time_s = 2.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("v_rear", "v_front", "name"),
    [(-1.0, 10.0, "v_rear_mps"), (10.0, -0.1, "v_front_mps"), (math.nan, 1.0, "v_rear_mps")],
)
def test_bad_longitudinal_speed_raises(v_rear, v_front, name):
    with pytest.raises(ValueError, match=name):
        longitudinal_safe_distance(v_rear, v_front)


def test_bad_lateral_speed_raises():
    with pytest.raises(ValueError, match="u2_mps"):
        lateral_safe_distance(0.0, np.array([0.0, math.inf]))


def test_bad_kinematics_raise():
    with pytest.raises(ValueError, match="ob_vx_mps"):
        safe_distances(0, 30, 0, 0, 10, -1.0, 0, 0)
    with pytest.raises(ValueError, match="ob_width_m"):
        rss_state(0, 30, 0, 0, 10, 20, 0, 0, ego_length_m=4.5, ego_width_m=1.8,
                  ob_length_m=4.5, ob_width_m=-1.0)  # fmt: skip


# --- side awareness ----------------------------------------------------------------------------


def test_obstacle_ahead_ego_is_rear():
    sx, _ = safe_distances(0.0, 30.0, 0.0, 0.0, 50.0, 27.0, 0.0, 0.0)
    assert sx == pytest.approx(longitudinal_safe_distance(30.0, 27.0))


def test_obstacle_behind_and_faster_is_rear():
    sx, _ = safe_distances(0.0, 20.0, 0.0, 0.0, -30.0, 30.0, 0.0, 0.0)
    assert sx == pytest.approx(longitudinal_safe_distance(30.0, 20.0))
    assert sx != pytest.approx(longitudinal_safe_distance(20.0, 30.0))


def test_lateral_towards_sign_convention():
    # Y positive left. Obstacle on the left drifting right (vy < 0) approaches the ego.
    _, sy = safe_distances(0.0, 30.0, 0.0, 0.0, 10.0, 30.0, 3.5, -1.0)
    assert sy == pytest.approx(lateral_safe_distance(0.0, 1.0))
    # The same drift for an obstacle on the right moves it away.
    _, sy = safe_distances(0.0, 30.0, 0.0, 0.0, 10.0, 30.0, -3.5, -1.0)
    assert sy == pytest.approx(lateral_safe_distance(0.0, -1.0))
    # Ego drifting left towards an obstacle on its left.
    _, sy = safe_distances(0.0, 30.0, 0.0, 0.5, 10.0, 30.0, 3.5, 0.0)
    assert sy == pytest.approx(lateral_safe_distance(0.5, 0.0))
    # Laterally level: the conservative (larger) reading.
    _, sy = safe_distances(0.0, 30.0, 0.0, 0.5, 10.0, 30.0, 0.0, 0.0)
    assert sy == pytest.approx(lateral_safe_distance(0.5, 0.0))


def test_safe_distances_vectorised_matches_scalar_calls():
    rng = np.random.default_rng(0)
    n = 20
    ob = dict(
        x=rng.uniform(-100, 100, n),
        vx=rng.uniform(0, 40, n),
        y=rng.uniform(-5, 5, n),
        vy=rng.uniform(-2, 2, n),
    )
    sx, sy = safe_distances(0.0, 30.0, 0.0, 0.3, ob["x"], ob["vx"], ob["y"], ob["vy"])
    assert sx.shape == sy.shape == (n,)
    for j in range(n):
        sxj, syj = safe_distances(0.0, 30.0, 0.0, 0.3, ob["x"][j], ob["vx"][j], ob["y"][j],
                                  ob["vy"][j])  # fmt: skip
        assert sx[j] == pytest.approx(sxj)
        assert sy[j] == pytest.approx(syj)


def test_rss_state_gaps_and_violation():
    dims = dict(ego_length_m=4.5, ego_width_m=1.8, ob_length_m=4.5, ob_width_m=1.8)
    # ahead 50 m, adjacent lane (3.5 m), drifting towards the ego at 1 m/s
    s = rss_state(0.0, 30.0, 0.0, 0.0, np.array([50.0, 50.0, 300.0]), 27.0,
                  np.array([3.5, 7.0, 3.5]), -1.0, **dims)  # fmt: skip
    np.testing.assert_allclose(s.gap_x_m, [45.5, 45.5, 295.5])
    np.testing.assert_allclose(s.gap_y_m, [1.7, 5.2, 1.7])
    np.testing.assert_array_equal(s.lon_unsafe, [True, True, False])
    np.testing.assert_array_equal(s.lat_unsafe, [True, False, True])
    np.testing.assert_array_equal(s.violation, [True, False, False])
    overlap = rss_state(0.0, 10.0, 0.0, 0.0, 2.0, 10.0, 0.5, 0.0, **dims)
    assert overlap.gap_x_m == 0.0 and overlap.gap_y_m == 0.0 and overlap.violation is True


# --- properties --------------------------------------------------------------------------------


@given(v1=speeds, v2=speeds, vf=speeds)
def test_longitudinal_non_decreasing_in_rear_speed(v1, v2, vf):
    lo, hi = sorted((v1, v2))
    d_lo = longitudinal_safe_distance(lo, vf)
    assert d_lo >= 0.0
    assert longitudinal_safe_distance(hi, vf) >= d_lo


@given(vr=speeds, v1=speeds, v2=speeds)
def test_longitudinal_non_increasing_in_front_speed(vr, v1, v2):
    lo, hi = sorted((v1, v2))
    assert longitudinal_safe_distance(vr, hi) <= longitudinal_safe_distance(vr, lo)


@given(a=lat_speeds, b=lat_speeds, other=lat_speeds, rho=st.floats(0.1, 2.0))
def test_lateral_non_decreasing_and_symmetric(a, b, other, rho):
    p = RSSParams(response_time_s=rho)
    lo, hi = sorted((a, b))
    d_lo = lateral_safe_distance(lo, other, p)
    assert d_lo >= p.lat_margin_m
    assert lateral_safe_distance(hi, other, p) >= d_lo
    assert lateral_safe_distance(other, hi, p) >= lateral_safe_distance(other, lo, p)
    assert lateral_safe_distance(a, other, p) == pytest.approx(lateral_safe_distance(other, a, p))


# --- cross-check against Intel's ad-rss-lib ------------------------------------------------------


@pytest.fixture(scope="module")
def adrss():
    with warnings.catch_warnings():  # boost.python re-registers a converter on import
        warnings.simplefilter("ignore", RuntimeWarning)
        return pytest.importorskip("ad_rss", reason="ad-rss Python bindings not installed")


def _object_state(ad, p: RSSParams, v_lon: float, v_lat: float):
    """ad-rss RelativeObjectState (structured part) with our dynamics and a point velocity."""
    phys, world = ad.physics, ad.rss.world
    dyn = world.RssDynamics()
    dyn.alpha_lon.accel_max = phys.Acceleration(p.accel_max_mps2)
    dyn.alpha_lon.brake_max = phys.Acceleration(-p.brake_max_mps2)
    dyn.alpha_lon.brake_min = phys.Acceleration(-p.brake_min_mps2)
    dyn.alpha_lon.brake_min_correct = phys.Acceleration(-0.5 * p.brake_min_mps2)
    dyn.alpha_lat.accel_max = phys.Acceleration(p.lat_accel_max_mps2)
    dyn.alpha_lat.brake_min = phys.Acceleration(-p.lat_brake_min_mps2)
    dyn.lateral_fluctuation_margin = phys.Distance(p.lat_margin_m)
    dyn.response_time = phys.Duration(p.response_time_s)
    dyn.max_speed_on_acceleration = phys.Speed(100.0)  # never reached by the inputs used
    dyn.min_longitudinal_safety_distance = phys.Distance(0.0)
    # The unstructured members are unused here but must hold valid values.
    uns = dyn.unstructured_settings
    uns.pedestrian_turning_radius = phys.Distance(2.0)
    uns.drive_away_max_angle = phys.Angle(2.4)
    uns.vehicle_yaw_rate_change = phys.AngularAcceleration(0.3)
    uns.vehicle_min_radius = phys.Distance(3.5)
    uns.vehicle_trajectory_calculation_step = phys.Duration(0.2)
    dyn.unstructured_settings = uns

    state = ad.rss.core.RelativeObjectState()
    state.object_type = world.ObjectType.OtherVehicle
    state.dynamics = dyn
    obj = state.unstructured_object_state
    obj.yaw, obj.steering_angle = phys.Angle(0.0), phys.Angle(0.0)
    obj.yaw_rate = phys.AngularVelocity(0.0)
    obj.dimension = phys.Dimension2D()
    obj.dimension.length, obj.dimension.width = phys.Distance(4.5), phys.Distance(1.8)
    obj.center_point = phys.Distance2D()
    obj.center_point.x, obj.center_point.y = phys.Distance(0.0), phys.Distance(0.0)
    obj.speed_range = phys.SpeedRange()
    obj.speed_range.minimum, obj.speed_range.maximum = phys.Speed(-50.0), phys.Speed(50.0)
    state.unstructured_object_state = obj
    sos = state.structured_object_state
    vel = sos.velocity
    vel.speed_lon_min = vel.speed_lon_max = phys.Speed(v_lon)
    vel.speed_lat_min = vel.speed_lat_max = phys.Speed(v_lat)
    sos.velocity = vel
    sos.distance_to_enter_intersection = phys.Distance(1000.0)
    sos.distance_to_leave_intersection = phys.Distance(1000.0)
    state.structured_object_state = sos
    return state


@st.composite
def rss_params(draw):
    b_min = draw(st.floats(1.0, 6.0))
    return RSSParams(
        response_time_s=draw(st.floats(0.1, 2.0)),
        accel_max_mps2=draw(st.floats(0.5, 5.0)),
        brake_min_mps2=b_min,
        brake_max_mps2=draw(st.floats(b_min, 10.0)),
        lat_accel_max_mps2=draw(st.floats(0.05, 1.0)),
        lat_brake_min_mps2=draw(st.floats(0.2, 2.0)),
        lat_margin_m=round(draw(st.floats(0.0, 0.5)), 4),
    )


@settings(max_examples=150, deadline=None)
@given(p=rss_params(), v_rear=adrss_speeds, v_front=adrss_speeds)
def test_longitudinal_matches_ad_rss(adrss, p, v_rear, v_front):
    out = adrss.physics.Distance(0.0)
    ok = adrss.rss.structured.calculateSafeLongitudinalDistanceSameDirection(
        _object_state(adrss, p, v_front, 0.0), _object_state(adrss, p, v_rear, 0.0), out
    )
    assert ok
    assert longitudinal_safe_distance(v_rear, v_front, p) == pytest.approx(
        out.mDistance, rel=1e-9, abs=1e-9
    )


@settings(max_examples=150, deadline=None)
@given(p=rss_params(), u1=adrss_lat_speeds, u2=adrss_lat_speeds)
def test_lateral_matches_ad_rss(adrss, p, u1, u2):
    # ad-rss: left object first, lateral speeds positive to the right. So the left car's speed
    # towards the right car is +v_left and the right car's speed towards the left car is -v_right.
    # ad-rss clips after adding the margin ([mu + S]_+) where the notes use mu + [S]_+; the two
    # agree whenever S >= 0 and ours is then never smaller, hence the max with mu.
    out = adrss.physics.Distance(0.0)
    ok = adrss.rss.structured.calculateSafeLateralDistance(
        _object_state(adrss, p, 20.0, u1), _object_state(adrss, p, 20.0, -u2), out
    )
    assert ok
    assert lateral_safe_distance(u1, u2, p) == pytest.approx(
        max(out.mDistance, p.lat_margin_m), rel=1e-9, abs=1e-9
    )


@pytest.mark.parametrize("shift", [(120.0, 0.0), (0.0, -7.0), (-35.0, 5.25)])
def test_rss_state_is_translation_invariant(shift: tuple[float, float]) -> None:
    """Only relative positions count: moving ego and obstacles together changes nothing (the
    other tests put the ego at the origin, where ``ob - ego`` and ``ob + ego`` agree)."""
    from oapp_sumo.core.rss import rss_state

    dims = {"ego_length_m": 4.5, "ego_width_m": 1.8, "ob_length_m": 4.5, "ob_width_m": 1.8}
    ox = np.array([12.0, -9.0, 30.0, 6.0, 3.0, 300.0, 20.0])
    oy = np.array([0.5, 3.5, -3.5, 2.2, -2.0, 0.0, 9.0])
    ovy = np.array([0.0, -1.0, 1.5, -0.8, 0.6, 0.0, 0.0])
    dx, dy = shift
    a = rss_state(0.0, 25.0, 0.0, 0.3, ox, 22.0, oy, ovy, **dims)
    b = rss_state(dx, 25.0, dy, 0.3, ox + dx, 22.0, oy + dy, ovy, **dims)
    for name in ("gap_x_m", "gap_y_m", "sigma_x_m", "sigma_y_m"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), atol=1e-9, err_msg=name)
    for name in ("lon_unsafe", "lat_unsafe", "violation"):
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name), err_msg=name)
    assert np.any(a.violation) and not np.all(a.violation)  # the cases are not all alike


# --- gaps found by mutation testing (docs/testing.md) -----------------------------------------

_KIN = {"ego_x_m": 0.0, "ego_vx_mps": 30.0, "ego_y_m": 0.0, "ego_vy_mps": 0.0,
        "ob_x_m": 40.0, "ob_vx_mps": 25.0, "ob_y_m": 3.5, "ob_vy_mps": 0.0}  # fmt: skip
_DIMS = {"ego_length_m": 4.5, "ego_width_m": 1.8, "ob_length_m": 4.5, "ob_width_m": 1.8}
_BAD = {"finite": math.nan, "nonnegative": -1.0}
_KIND = {"ego_x_m": "finite", "ego_vx_mps": "nonnegative", "ego_y_m": "finite",
         "ego_vy_mps": "finite", "ob_x_m": "finite", "ob_vx_mps": "nonnegative",
         "ob_y_m": "finite", "ob_vy_mps": "finite"}  # fmt: skip


@pytest.mark.parametrize("name", list(_KIND) + list(_DIMS))
def test_rss_state_error_names_the_argument(name: str) -> None:
    """Each bad argument is reported under its own name, at the start of the message."""
    bad = _BAD[_KIND.get(name, "nonnegative")]
    args = {**_KIN, **_DIMS, name: bad}
    with pytest.raises(ValueError, match=rf"^{name} must be finite"):
        rss_state(*(args[k] for k in _KIN), **{k: args[k] for k in _DIMS})
    if name in _KIN:
        with pytest.raises(ValueError, match=rf"^{name} must be finite"):
            safe_distances(**{**_KIN, name: bad})


@pytest.mark.parametrize(
    ("func", "args", "name"),
    [
        (longitudinal_safe_distance, (-1.0, 10.0), "v_rear_mps"),
        (longitudinal_safe_distance, (10.0, -1.0), "v_front_mps"),
        (lateral_safe_distance, (math.nan, 0.0), "u1_mps"),
        (lateral_safe_distance, (0.0, math.inf), "u2_mps"),
        (max_safe_speed, (math.nan, 10.0), "gap_m"),
        (max_safe_speed, (10.0, -1.0), "v_front_mps"),
    ],
)
def test_distance_error_names_the_argument(func, args, name: str) -> None:
    with pytest.raises(ValueError, match=rf"^{name} must be finite"):
        func(*args)


def test_brake_order_error_names_both_fields() -> None:
    with pytest.raises(
        ValueError,
        match=r"^RSSParams\.brake_max_mps2 must be >= brake_min_mps2 \(4\.0\), got 3\.0$",
    ):
        RSSParams(brake_max_mps2=3.0)


def test_ego_kinematics_and_sizes_may_be_arrays() -> None:
    """Vectorised over ego states too: each entry equals the scalar call."""
    ex = np.array([0.0, 10.0])
    evx = np.array([30.0, 20.0])
    ey = np.array([0.0, 1.0])
    evy = np.array([0.5, -0.5])
    le = np.array([4.5, 5.0])
    we = np.array([1.8, 2.0])
    s = rss_state(ex, evx, ey, evy, 40.0, 25.0, 3.5, 0.0, ego_length_m=le, ego_width_m=we,
                  ob_length_m=4.5, ob_width_m=1.8)  # fmt: skip
    sx, sy = safe_distances(ex, evx, ey, evy, 40.0, 25.0, 3.5, 0.0)
    for j in range(2):
        one = rss_state(ex[j], evx[j], ey[j], evy[j], 40.0, 25.0, 3.5, 0.0, ego_length_m=le[j],
                        ego_width_m=we[j], ob_length_m=4.5, ob_width_m=1.8)  # fmt: skip
        for field in RSSState._fields:
            assert getattr(s, field)[j] == getattr(one, field), field
        assert (sx[j], sy[j]) == (one.sigma_x_m, one.sigma_y_m)
    # hand values: x gap 40 - 4.5 and 30 - 4.75; y gap 3.5 - 1.8 and 2.5 - 1.9
    np.testing.assert_allclose(s.gap_x_m, [35.5, 25.25])
    np.testing.assert_allclose(s.gap_y_m, [1.7, 0.6])


def test_level_obstacle_ego_is_the_rear_car() -> None:
    """ob_x == ego_x: the ego counts as the rear car (module docstring: ob_x >= ego_x)."""
    sx, _ = safe_distances(5.0, 30.0, 0.0, 0.0, 5.0, 20.0, 3.5, 0.0)
    assert sx == longitudinal_safe_distance(30.0, 20.0)
    assert sx != longitudinal_safe_distance(20.0, 30.0)


@pytest.mark.parametrize(
    ("ob_y", "ego_vy", "u_ego"),
    [
        (0.0, -1.0, 1.0),  # level, ego drifting right: the larger (right-hand) reading
        (0.0, 1.0, 1.0),  # level, ego drifting left: the larger (left-hand) reading
        (0.5, -1.0, -1.0),  # 0.5 m to the left, ego drifting right: moving apart
        (-0.5, -1.0, 1.0),  # 0.5 m to the right, ego drifting right: towards it
        (-0.5, 1.0, -1.0),  # 0.5 m to the right, ego drifting left: apart
    ],
)
def test_lateral_side_with_ego_lateral_speed(ob_y: float, ego_vy: float, u_ego: float) -> None:
    """The ego's own lateral speed towards the obstacle is +vy on the left, -vy on the right."""
    _, sy = safe_distances(0.0, 30.0, 0.0, ego_vy, 10.0, 30.0, ob_y, 0.0)
    assert sy == lateral_safe_distance(u_ego, 0.0)
    assert lateral_safe_distance(1.0, 0.0) != lateral_safe_distance(-1.0, 0.0)


def test_gap_equal_to_the_safe_distance_is_unsafe() -> None:
    """A gap is safe only if it strictly exceeds the safe distance (binary-exact numbers).

    sigma_x(0, 0) = a/2 + a^2/(2 b_min) = 1.75 + 1.53125 = 3.28125 m (rho = 1, a = 3.5, b = 4);
    sigma_y(0, 0) = mu + 2 (a_lat/2 + a_lat^2/(2 b_lat)) = 0.25 + 2 (0.25 + 0.125) = 1 m.
    """
    p = RSSParams(lat_accel_max_mps2=0.5, lat_brake_min_mps2=1.0, lat_margin_m=0.25)
    zero = {"ego_length_m": 0.0, "ego_width_m": 0.0, "ob_length_m": 0.0, "ob_width_m": 0.0}
    s = rss_state(0.0, 0.0, 0.0, 0.0, 3.28125, 0.0, 1.0, 0.0, **zero, params=p)
    assert (s.sigma_x_m, s.sigma_y_m) == (3.28125, 1.0)
    assert (s.gap_x_m, s.gap_y_m) == (3.28125, 1.0)
    assert s.lon_unsafe is True and s.lat_unsafe is True and s.violation is True
    above = rss_state(0.0, 0.0, 0.0, 0.0, math.nextafter(3.28125, 9.0), 0.0,
                      math.nextafter(1.0, 9.0), 0.0, **zero, params=p)  # fmt: skip
    assert above.lon_unsafe is False and above.lat_unsafe is False


@pytest.mark.parametrize("rho", [0.5, 2.0])
def test_max_safe_speed_inverts_for_any_response_time(rho: float) -> None:
    p = RSSParams(response_time_s=rho)
    for v_rear, v_front in ((30.0, 27.0), (10.0, 0.0), (26.0, 30.0)):
        gap = longitudinal_safe_distance(v_rear, v_front, p)
        assert max_safe_speed(gap, v_front, p) == pytest.approx(v_rear, rel=1e-9)


def test_max_safe_speed_small_discriminant() -> None:
    """rho = 0.2 s, a = 1, b_min = 4: the quadratic v^2/8 + v/4 - 0.15625 = 0 for a 0.18125 m
    gap (d_lon(0.5, 0) = 0.1 + 0.02 + 0.7^2/8) has discriminant 0.140625 < 1 and root 0.5."""
    p = RSSParams(response_time_s=0.2, accel_max_mps2=1.0)
    assert longitudinal_safe_distance(0.5, 0.0, p) == pytest.approx(0.18125, abs=1e-15)
    assert max_safe_speed(0.18125, 0.0, p) == pytest.approx(0.5, abs=1e-12)


def test_max_safe_speed_broadcasts_one_array_argument() -> None:
    v = max_safe_speed(np.array([50.0, 100.0]), 20.0)
    assert v.shape == (2,)
    np.testing.assert_allclose(v, [max_safe_speed(50.0, 20.0), max_safe_speed(100.0, 20.0)])
    w = max_safe_speed(50.0, np.array([0.0, 20.0, 30.0]))
    assert w.shape == (3,)
    assert w[1] == max_safe_speed(50.0, 20.0)
