"""Tests for oapp_sumo.core.control: the LQR path tracker and the PI speed loop."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from oapp_sumo.core.control import (
    ControllerParams,
    TrackingController,
    TrackingDiagnostics,
    lateral_error_model,
    lqr_gain,
)
from oapp_sumo.core.dynamics import BicycleInput, BicycleParams, BicycleState, step

VEHICLE = BicycleParams()
PARAMS = ControllerParams()
DT = 0.05


def _straight_path(state: BicycleState) -> tuple[np.ndarray, np.ndarray]:
    xs = state.x_m + np.arange(-5.0, 95.0, 2.0)  # M = 50, as a local planner would give
    return np.column_stack((xs, np.zeros_like(xs))), np.zeros_like(xs)


def _lane_change_y(x: np.ndarray, x0: float = 60.0, length: float = 100.0, width: float = 3.5):
    """Quintic lane change of ``width`` between x0 and x0 + length, and its slope."""
    u = np.clip((x - x0) / length, 0.0, 1.0)
    y = width * (10 * u**3 - 15 * u**4 + 6 * u**5)
    dy = width * (30 * u**2 - 60 * u**3 + 30 * u**4) / length
    return y, dy


def _lane_change_path(state: BicycleState) -> tuple[np.ndarray, np.ndarray]:
    xs = state.x_m + np.arange(-5.0, 95.0, 2.0)
    y, dy = _lane_change_y(xs)
    return np.column_stack((xs, y)), np.arctan(dy)


def _closed_loop(start, path_fn, speed_ref, t_end, params=PARAMS, vehicle=VEHICLE, dt=DT):
    ctl = TrackingController(params, vehicle)
    s = start
    log = []
    for _ in range(round(t_end / dt)):
        pxy, pyaw = path_fn(s)
        u = ctl.command(s, pxy, pyaw, speed_ref, dt)
        s = step(s, u, dt, vehicle)
        log.append((s, u, ctl.diagnostics))
    return log


# ----------------------------------------------------------------------------- params
CTRL_FIELDS = [f.name for f in dataclasses.fields(ControllerParams)]
MAY_BE_ZERO = {
    "lqr_q_cross_track_rate_s2pm2",
    "lqr_q_heading_rate_s2prad2",
    "preview_time_s",
    "speed_ki_1ps2",
}


@pytest.mark.parametrize("name", CTRL_FIELDS)
def test_invalid_controller_params_name_the_field(name: str) -> None:
    for bad in (math.nan, math.inf, -1.0):
        with pytest.raises(ValueError, match=name):
            ControllerParams(**{name: bad})
    if name not in MAY_BE_ZERO:
        with pytest.raises(ValueError, match=name):
            ControllerParams(**{name: 0.0})
    else:
        ControllerParams(**{name: 0.0})


def test_cross_field_controller_checks() -> None:
    with pytest.raises(ValueError, match="steer_max_rad"):
        ControllerParams(steer_max_rad=2.0)
    with pytest.raises(ValueError, match="schedule_max_speed_mps"):
        ControllerParams(schedule_min_speed_mps=30.0, schedule_max_speed_mps=20.0)


def test_defaults() -> None:
    assert PARAMS.steer_max_rad == pytest.approx(math.radians(10.0))
    assert PARAMS.steer_rate_max_rps == pytest.approx(math.radians(30.0))


# ----------------------------------------------------------------------------- LQR
def test_lqr_gain_double_integrator_known_solution() -> None:
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0], [1.0]])
    k = lqr_gain(a, b, np.eye(2), np.array([[1.0]]))
    np.testing.assert_allclose(k, [[1.0, math.sqrt(3.0)]], atol=1e-10)


def _cost_matrix(a, b, q, r, k) -> np.ndarray:
    """P with J = x0' P x0 for u = -K x: solves (A-BK)'P + P(A-BK) + Q + K'RK = 0."""
    n = a.shape[0]
    ac = a - b @ k
    lhs = np.kron(np.eye(n), ac.T) + np.kron(ac.T, np.eye(n))
    rhs = -(q + k.T @ r @ k).reshape(-1, order="F")
    return np.linalg.solve(lhs, rhs).reshape((n, n), order="F")


@pytest.mark.parametrize("vx", [2.0, 10.0, 30.0, 60.0])
def test_lqr_gain_solves_riccati_and_stabilises(vx: float) -> None:
    a, b1, b2 = lateral_error_model(VEHICLE, vx)
    assert a.shape == (4, 4) and b1.shape == (4, 1) and b2.shape == (4, 1)
    q = np.diag([0.1, 0.0, 30.0, 0.0])
    r = np.array([[100.0]])
    k = lqr_gain(a, b1, q, r)
    closed = a - b1 @ k
    assert np.all(np.linalg.eigvals(closed).real < 0.0)
    p = _cost_matrix(a, b1, q, r, k)
    # P of the LQR gain solves the Riccati equation, and K = R^-1 B^T P
    residual = a.T @ p + p @ a - p @ b1 @ np.linalg.inv(r) @ b1.T @ p + q
    assert np.max(np.abs(residual)) < 1e-8 * max(1.0, np.max(np.abs(p)))
    np.testing.assert_allclose(np.linalg.inv(r) @ b1.T @ p, k, rtol=1e-6, atol=1e-12)
    # and no nearby gain does better
    rng = np.random.default_rng(int(vx))
    for _ in range(10):
        k2 = k * (1.0 + 0.05 * rng.standard_normal(k.shape))
        if np.all(np.linalg.eigvals(a - b1 @ k2).real < 0.0):
            assert np.trace(_cost_matrix(a, b1, q, r, k2)) >= np.trace(p) * (1 - 1e-9)
    ctl = TrackingController(PARAMS, VEHICLE)
    np.testing.assert_allclose(ctl.gain_at(vx), k[0], rtol=1e-9)


def test_gain_schedule_interpolates_between_grid_speeds() -> None:
    ctl = TrackingController(PARAMS, VEHICLE)
    g_lo = np.array(ctl.gain_at(30.0))
    g_hi = np.array(ctl.gain_at(30.5))
    np.testing.assert_allclose(ctl.gain_at(30.25), 0.5 * (g_lo + g_hi), rtol=1e-12)
    assert ctl.gain_at(0.0) == ctl.gain_at(PARAMS.schedule_min_speed_mps)
    assert ctl.gain_at(100.0) == ctl.gain_at(PARAMS.schedule_max_speed_mps)


# ----------------------------------------------------------------------------- limits
@st.composite
def _random_case(draw):
    m = draw(st.integers(min_value=2, max_value=50))
    x0 = draw(st.floats(min_value=-200.0, max_value=200.0))
    y0 = draw(st.floats(min_value=-200.0, max_value=200.0))
    h0 = draw(st.floats(min_value=-math.pi, max_value=math.pi))
    turns = draw(st.lists(st.floats(-0.5, 0.5), min_size=m, max_size=m))
    steps = draw(st.lists(st.floats(0.2, 10.0), min_size=m, max_size=m))
    heading = h0 + np.cumsum(turns)
    pts = np.column_stack(
        (
            x0 + np.concatenate(([0.0], np.cumsum(np.cos(heading[:-1]) * steps[:-1]))),
            y0 + np.concatenate(([0.0], np.cumsum(np.sin(heading[:-1]) * steps[:-1]))),
        )
    )
    state = BicycleState(
        x0 + draw(st.floats(-30.0, 30.0)),
        y0 + draw(st.floats(-30.0, 30.0)),
        draw(st.floats(-4.0, 4.0)),
        draw(st.floats(0.0, 45.0)),
        draw(st.floats(-3.0, 3.0)),
        draw(st.floats(-1.0, 1.0)),
    )
    return pts, heading, state


@given(
    case=_random_case(),
    dt=st.floats(min_value=0.005, max_value=0.2),
    prior=st.floats(min_value=-1.0, max_value=1.0),
    speed_ref=st.floats(min_value=0.0, max_value=50.0),
    calls=st.integers(min_value=1, max_value=5),
)
@settings(max_examples=200, deadline=None)
def test_commands_respect_steering_and_rate_limits(case, dt, prior, speed_ref, calls) -> None:
    pts, yaw, state = case
    ctl = TrackingController(PARAMS, VEHICLE)
    ctl.reset(prior * PARAMS.steer_max_rad)
    last = ctl.steer_rad
    for _ in range(calls):
        u = ctl.command(state, pts, yaw, speed_ref, dt)
        assert isinstance(u, BicycleInput)
        assert abs(u.steer_rad) <= PARAMS.steer_max_rad + 1e-12
        assert abs(u.steer_rad - last) <= PARAMS.steer_rate_max_rps * dt + 1e-12
        assert -PARAMS.brake_max_mps2 <= u.accel_mps2 <= PARAMS.accel_max_mps2
        d = ctl.diagnostics
        assert d.steer_rad == u.steer_rad
        if not d.steer_rate_limited:
            assert d.steer_saturated == (abs(d.steer_request_rad) > PARAMS.steer_max_rad)
        assert all(
            math.isfinite(v)
            for v in (d.cross_track_error_m, d.heading_error_rad, d.path_curvature_1pm)
        )
        last = u.steer_rad


def test_rate_limit_and_saturation_flags() -> None:
    ctl = TrackingController(PARAMS, VEHICLE)
    s = BicycleState(0.0, -20.0, 0.0, 30.0)  # far right of the path: wants full left
    pxy, pyaw = _straight_path(s)
    u = ctl.command(s, pxy, pyaw, 30.0, DT)
    assert u.steer_rad == pytest.approx(PARAMS.steer_rate_max_rps * DT)
    assert ctl.diagnostics.steer_rate_limited
    assert not ctl.diagnostics.steer_saturated
    for _ in range(20):
        u = ctl.command(s, pxy, pyaw, 30.0, DT)
    assert u.steer_rad == pytest.approx(PARAMS.steer_max_rad)
    assert ctl.diagnostics.steer_saturated
    ctl.reset()
    assert ctl.steer_rad == 0.0
    assert ctl.diagnostics.steer_rad == 0.0


@pytest.mark.parametrize("prior", [-1.0, -0.9, 0.0])
@pytest.mark.parametrize(("y0", "yaw0"), [(20.0, 0.0), (3.0, 0.3)])
def test_right_hand_steering_limit_fixed_cases(prior: float, y0: float, yaw0: float) -> None:
    """Far left of the path (or heading away to the left) the tracker wants full right
    lock: it stops exactly at -steer_max_rad."""
    ctl = TrackingController(PARAMS, VEHICLE)
    ctl.reset(prior * PARAMS.steer_max_rad)
    s = BicycleState(0.0, y0, yaw0, 30.0)
    pxy, pyaw = _straight_path(s)
    for _ in range(30):
        u = ctl.command(s, pxy, pyaw, 30.0, DT)
        assert u.steer_rad >= -PARAMS.steer_max_rad
    assert u.steer_rad == -PARAMS.steer_max_rad
    d = ctl.diagnostics
    assert d.steer_saturated
    assert d.steer_request_rad < -PARAMS.steer_max_rad
    assert d.steer_rad == u.steer_rad


def test_right_hand_limit_mirrors_the_left_one() -> None:
    left, right = TrackingController(PARAMS, VEHICLE), TrackingController(PARAMS, VEHICLE)
    for y in (-20.0, 20.0):
        ctl = left if y < 0 else right
        s = BicycleState(0.0, y, 0.0, 30.0)
        pxy, pyaw = _straight_path(s)
        for _ in range(30):
            ctl.command(s, pxy, pyaw, 30.0, DT)
    assert left.steer_rad == PARAMS.steer_max_rad
    assert right.steer_rad == -left.steer_rad


def test_reset_and_command_validation() -> None:
    ctl = TrackingController(PARAMS, VEHICLE)
    with pytest.raises(ValueError, match="steer_rad"):
        ctl.reset(math.radians(11.0))
    with pytest.raises(ValueError, match="steer_rad"):
        ctl.reset(math.nan)
    s = BicycleState(0.0, 0.0, 0.0, 10.0)
    pxy, pyaw = _straight_path(s)
    with pytest.raises(ValueError, match="dt_s"):
        ctl.command(s, pxy, pyaw, 10.0, 0.0)
    with pytest.raises(ValueError, match="speed_ref_mps"):
        ctl.command(s, pxy, pyaw, -1.0, DT)
    with pytest.raises(ValueError, match="speed_ref_mps"):
        ctl.command(s, pxy, pyaw, math.nan, DT)
    with pytest.raises(ValueError, match="path_xy"):
        ctl.command(s, pxy[:1], pyaw[:1], 10.0, DT)
    with pytest.raises(ValueError, match="path_yaw_rad"):
        ctl.command(s, pxy, pyaw[:-1], 10.0, DT)
    bad = pxy.copy()
    bad[3] = bad[2]
    with pytest.raises(ValueError, match="distinct"):
        ctl.command(s, bad, pyaw, 10.0, DT)
    bad_yaw = pyaw.copy()
    bad_yaw[7] = math.nan
    with pytest.raises(ValueError, match="finite"):
        ctl.command(s, pxy, bad_yaw, 10.0, DT)


# ----------------------------------------------------------------------------- errors
def test_error_signs() -> None:
    ctl = TrackingController(PARAMS, VEHICLE)
    s = BicycleState(10.0, 0.7, 0.05, 30.0)  # left of the path, pointing further left
    pxy, pyaw = _straight_path(s)
    u = ctl.command(s, pxy, pyaw, 30.0, DT)
    d = ctl.diagnostics
    assert d.cross_track_error_m == pytest.approx(0.7)
    assert d.heading_error_rad == pytest.approx(0.05)
    assert u.steer_rad < 0.0  # steers right, back to the path
    assert 0 <= d.nearest_index < pxy.shape[0] - 1


def test_projection_beyond_the_path_ends() -> None:
    ctl = TrackingController(ControllerParams(preview_time_s=0.0), VEHICLE)
    pxy = np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]])
    pyaw = np.zeros(3)
    for x in (-15.0, 35.0):
        ctl.command(BicycleState(x, -1.2, 0.0, 10.0), pxy, pyaw, 10.0, DT)
        assert ctl.diagnostics.cross_track_error_m == pytest.approx(-1.2)


# ----------------------------------------------------------------------------- closed loop
def test_on_a_straight_path_nothing_moves() -> None:
    log = _closed_loop(BicycleState(0.0, 0.0, 0.0, 30.0), _straight_path, 30.0, 10.0)
    assert all(u.steer_rad == 0.0 for _, u, _ in log)
    s = log[-1][0]
    assert s.y_m == 0.0 and s.yaw_rad == 0.0


@pytest.mark.parametrize("tyres", ["linear", "saturated"])
@pytest.mark.parametrize("dt", [0.02, 0.05, 0.1])
def test_converges_from_1m_offset_at_30mps(tyres: str, dt: float) -> None:
    vehicle = dataclasses.replace(VEHICLE, tyre_model=tyres)
    log = _closed_loop(
        BicycleState(0.0, 1.0, 0.0, 30.0), _straight_path, 30.0, 15.0, vehicle=vehicle, dt=dt
    )
    y = np.array([s.y_m for s, _, _ in log])
    t = dt * np.arange(1, len(log) + 1)
    steer = np.array([u.steer_rad for _, u, _ in log])
    assert y.min() > -0.02  # overshoot below 2 cm
    assert np.all(np.abs(y[t >= 4.0]) < 0.05)  # settled within 4 s
    assert abs(y[-1]) < 1e-4  # no steady-state error
    assert abs(log[-1][0].yaw_rad) < 1e-5
    assert np.max(np.abs(steer)) < math.radians(3.0)
    # no oscillation: the steering changes sign at most twice on the way back
    signs = np.sign(steer[np.abs(steer) > 1e-6])
    assert np.count_nonzero(np.diff(signs)) <= 2


@pytest.mark.parametrize("tyres", ["linear", "saturated"])
def test_follows_a_3p5m_lane_change_at_30mps(tyres: str) -> None:
    vehicle = dataclasses.replace(VEHICLE, tyre_model=tyres)
    log = _closed_loop(
        BicycleState(0.0, 0.0, 0.0, 30.0), _lane_change_path, 30.0, 10.0, vehicle=vehicle
    )
    xs = np.array([s.x_m for s, _, _ in log])
    ys = np.array([s.y_m for s, _, _ in log])
    y_ref, _ = _lane_change_y(xs)
    steer = np.array([u.steer_rad for _, u, _ in log])
    assert np.max(np.abs(ys - y_ref)) < 0.1
    assert np.max(np.abs(steer)) < PARAMS.steer_max_rad
    assert not any(d.steer_saturated for _, _, d in log)
    assert ys[-1] == pytest.approx(3.5, abs=0.01)
    # the manoeuvre is carried out by the dynamics: the car yaws and slips sideways
    assert max(abs(s.sideslip_rad) for s, _, _ in log) > math.radians(0.05)
    assert max(abs(s.yaw_rate_rps) for s, _, _ in log) > 0.02


def test_swerve_is_not_filtered_away() -> None:
    # a sharp 1.5 m jog over 30 m at 30 m/s: the car must follow most of it, with real
    # steering, yaw and sideslip, rather than smoothing it out.
    def jog(state):
        xs = state.x_m + np.arange(-5.0, 95.0, 1.0)
        y, dy = _lane_change_y(xs, x0=80.0, length=30.0, width=1.5)
        return np.column_stack((xs, y)), np.arctan(dy)

    log = _closed_loop(BicycleState(0.0, 0.0, 0.0, 30.0), jog, 30.0, 6.0)
    ys = np.array([s.y_m for s, _, _ in log])
    xs = np.array([s.x_m for s, _, _ in log])
    y_ref, _ = _lane_change_y(xs, x0=80.0, length=30.0, width=1.5)
    assert np.max(np.abs(ys - y_ref)) < 0.3
    assert max(abs(u.steer_rad) for _, u, _ in log) > math.radians(1.0)
    assert max(abs(s.sideslip_rad) for s, _, _ in log) > math.radians(0.5)


def test_tracks_a_circle_with_zero_steady_state_error() -> None:
    radius = 300.0
    vehicle = dataclasses.replace(VEHICLE, tyre_model="linear")

    def circle(state):
        ang0 = math.atan2(state.x_m, radius - state.y_m)
        ang = ang0 + np.arange(-5.0, 95.0, 2.0) / radius
        pts = np.column_stack((radius * np.sin(ang), radius - radius * np.cos(ang)))
        return pts, ang

    log = _closed_loop(BicycleState(0.0, 0.0, 0.0, 25.0), circle, 25.0, 20.0, vehicle=vehicle)
    e1 = [d.cross_track_error_m for _, _, d in log]
    assert abs(e1[-1]) < 0.02
    assert max(abs(e) for e in e1) < 0.1


# ----------------------------------------------------------------------------- speed
@pytest.mark.parametrize(("v0", "v_ref"), [(20.0, 30.0), (30.0, 10.0), (0.0, 5.0), (5.0, 0.0)])
def test_speed_tracking_within_limits(v0: float, v_ref: float) -> None:
    log = _closed_loop(BicycleState(0.0, 0.0, 0.0, v0), _straight_path, v_ref, 20.0)
    acc = np.array([u.accel_mps2 for _, u, _ in log])
    v = np.array([s.vx_mps for s, _, _ in log])
    assert np.all(acc <= PARAMS.accel_max_mps2 + 1e-12)
    assert np.all(acc >= -PARAMS.brake_max_mps2 - 1e-12)
    assert abs(v[-1] - v_ref) < 0.01
    # anti-windup: saturation early on does not cause a large overshoot
    if v_ref > v0:
        assert v.max() < v_ref + 0.3
    else:
        assert v.min() > v_ref - 0.3
    # the limits are actually used when the error is large
    if abs(v_ref - v0) >= 10.0:
        assert np.max(np.abs(acc)) == pytest.approx(
            PARAMS.accel_max_mps2 if v_ref > v0 else PARAMS.brake_max_mps2
        )


def test_speed_loop_holds_speed_in_a_turn() -> None:
    # cornering drag (F_yf sin δ) slows the car; the integrator must make up for it
    radius = 150.0

    def circle(state):
        ang0 = math.atan2(state.x_m, radius - state.y_m)
        ang = ang0 + np.arange(-5.0, 95.0, 2.0) / radius
        return np.column_stack((radius * np.sin(ang), radius - radius * np.cos(ang))), ang

    log = _closed_loop(BicycleState(0.0, 0.0, 0.0, 20.0), circle, 20.0, 30.0)
    assert log[-1][0].vx_mps == pytest.approx(20.0, abs=0.01)


def test_accel_feedforward_is_added_before_limits() -> None:
    ctl = TrackingController(PARAMS, VEHICLE)
    s = BicycleState(0.0, 0.0, 0.0, 20.0)
    pxy, pyaw = _straight_path(s)
    assert ctl.command(s, pxy, pyaw, 20.0, DT, accel_ff_mps2=1.5).accel_mps2 == pytest.approx(1.5)
    assert ctl.command(s, pxy, pyaw, 20.0, DT, accel_ff_mps2=-50.0).accel_mps2 == pytest.approx(
        -PARAMS.brake_max_mps2
    )
    assert ctl.diagnostics.accel_saturated


# ------------------------------------------- gaps found by mutation testing (docs/testing.md)
def test_params_limits_are_strict() -> None:
    with pytest.raises(ValueError, match=r"^steer_max_rad must be < pi/2"):
        ControllerParams(steer_max_rad=0.5 * math.pi)
    with pytest.raises(ValueError, match=r"^schedule_max_speed_mps=2\.0 must be >"):
        ControllerParams(schedule_min_speed_mps=2.0, schedule_max_speed_mps=2.0)


def test_command_messages_start_with_the_argument_name() -> None:
    c = TrackingController(PARAMS, VEHICLE)
    s = BicycleState(0.0, 0.0, 0.0, 10.0)
    xy = np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]])
    yaw = np.zeros(3)
    cases = [
        ((s, xy, yaw, 10.0, 0.0), {}, r"^dt_s must be finite and > 0"),
        ((s, xy, yaw, -1.0, 0.1), {}, r"^speed_ref_mps must be finite and >= 0"),
        ((s, xy, yaw, 10.0, 0.1), {"accel_ff_mps2": math.nan}, r"^accel_ff_mps2 must be finite"),
        ((s, np.zeros((3, 3)), yaw, 10.0, 0.1), {}, r"^path_xy must have shape \(M, 2\)"),
        ((s, xy, np.zeros(2), 10.0, 0.1), {}, r"^path_yaw_rad must have shape \(3,\), got \(2,\)$"),
        ((s, xy, np.array([0.0, math.nan, 0.0]), 10.0, 0.1), {}, r"^path_xy and path_yaw_rad must"),
    ]
    for args, kwargs, msg in cases:
        with pytest.raises(ValueError, match=msg):
            c.command(*args, **kwargs)


def _errors(path_xy, path_yaw, x, y, yaw) -> TrackingDiagnostics:
    c = TrackingController(PARAMS, VEHICLE)
    c.command(BicycleState(x, y, yaw, 10.0), np.array(path_xy), np.array(path_yaw), 10.0, 0.05)
    return c.diagnostics


def test_path_heading_is_interpolated_along_the_segment_and_held_beyond_the_end() -> None:
    """Headings 0, 0.1, 0.2 at the waypoints: halfway along the first segment the path
    heading is 0.05; beyond the end of a one-segment path it stays at the last heading."""
    d = _errors([[0, 0], [10, 0], [20, 2]], [0.0, 0.1, 0.2], 5.0, 1.0, 0.05)
    assert (d.nearest_index, d.cross_track_error_m) == (0, pytest.approx(1.0))
    assert d.heading_error_rad == pytest.approx(0.0, abs=1e-12)
    d = _errors([[0, 0], [10, 0]], [0.0, 0.2], 15.0, -1.0, 0.2)
    assert d.cross_track_error_m == pytest.approx(-1.0)
    assert d.heading_error_rad == pytest.approx(0.0, abs=1e-12)


def test_projection_outside_a_corner_picks_the_nearer_segment() -> None:
    """A left corner at (10, 0); the CoG at (14, 1) is 4 m right of the second segment and
    (with that segment clipped at its start) farther from the first: e1 = -4 m on segment 1.
    Before the start it is on the first segment's extension: e1 = +1 m at (-3, 1)."""
    corner = ([[0, 0], [10, 0], [10, 10]], [0.0, math.pi / 2, math.pi / 2])
    d = _errors(*corner, 14.0, 1.0, math.pi / 2)
    assert (d.nearest_index, d.cross_track_error_m) == (1, pytest.approx(-4.0))
    d = _errors(*corner, -3.0, 1.0, 0.0)
    assert (d.nearest_index, d.cross_track_error_m) == (0, pytest.approx(1.0))
    three = ([[0, 0], [10, 0], [20, 0], [30, 0]], [0.0, 0.0, 0.0, 0.0])
    d = _errors(*three, 35.0, 2.0, 0.0)
    assert (d.nearest_index, d.cross_track_error_m) == (2, pytest.approx(2.0))
    d = _errors(*three, -5.0, -2.0, 0.0)
    assert (d.nearest_index, d.cross_track_error_m) == (0, pytest.approx(-2.0))


def test_a_hairpin_path_extends_its_last_segment_beyond_the_end() -> None:
    """A path that turns back: the CoG on the last segment's extension, 3 segment lengths
    beyond its start, is 0 m from that (extended) segment, while the last waypoint is
    about 10 m away and the first segment's backward extension 2 or 3 m. With the last
    segment extended (two segments, and three) the CoG is on segment M - 2 with e1 = 0,
    heading along it: e2 = 0 (if the end were not extended, segment 0 would be nearer)."""
    h = math.atan2(1.0, -5.0)
    two = ([[0, 0], [10, 0], [5, 1]], [0.0, h, h])
    d = _errors(*two, -5.0, 3.0, h)  # (10, 0) + 3 (-5, 1)
    assert (d.nearest_index, d.cross_track_error_m) == (1, pytest.approx(0.0, abs=1e-12))
    assert d.heading_error_rad == pytest.approx(0.0, abs=1e-12)
    h1 = math.atan2(-1.0, 2.0)
    three = ([[0, 0], [10, 0], [12, -1], [7, 0]], [0.0, h1, h, h])
    d = _errors(*three, -3.0, 2.0, h)  # (12, -1) + 3 (-5, 1)
    assert (d.nearest_index, d.cross_track_error_m) == (2, pytest.approx(0.0, abs=1e-12))
    assert d.heading_error_rad == pytest.approx(0.0, abs=1e-12)


def test_curvature_feedforward_reads_the_segment_a_preview_distance_ahead() -> None:
    """Segments of 10 m; the heading turns by 0.1 rad over the third one (curvature
    0.01 1/m) and not before. At 10 m/s with a 0.2 s preview (2 m) the CoG 1 m before the
    end of segment 1 (or 1.5 m) reads segment 2: 0.01 1/m; 3 m before it still reads
    segment 1: 0; on segment 2 itself it is 0.1 rad / 10 m."""
    path = ([[0, 0], [10, 0], [20, 0], [30, 0]], [0.0, 0.0, 0.0, 0.1])
    assert _errors(*path, 19.0, 0.0, 0.0).path_curvature_1pm == pytest.approx(0.01)
    assert _errors(*path, 18.5, 0.0, 0.0).path_curvature_1pm == pytest.approx(0.01)  # 0.5 m in
    assert _errors(*path, 25.0, 0.0, 0.0).path_curvature_1pm == pytest.approx(0.01)  # on it
    assert _errors(*path, 17.0, 0.0, 0.0).path_curvature_1pm == 0.0
    assert _errors(*path, 5.0, 0.0, 0.0).path_curvature_1pm == 0.0


def _grid_gain(v: float) -> np.ndarray:
    """The LQR gain designed at speed v [m/s] itself, with the default weights."""
    q = np.diag([0.1, 0.0, 30.0, 0.0])
    a, b1, _ = lateral_error_model(VEHICLE, v)
    return lqr_gain(a, b1, q, np.array([[100.0]]))[0]


def test_gain_schedule_first_and_last_intervals() -> None:
    """Grid 2.0, 2.5, …, 60.0 m/s: 2.25 m/s is halfway between the gains designed at 2.0 and
    2.5 m/s, 59.75 m/s halfway between 59.5 and 60 (the end rows are not used beyond their
    grid point)."""
    ctl = TrackingController(PARAMS, VEHICLE)
    for v_lo, v_hi in ((2.0, 2.5), (59.5, 60.0)):
        want = 0.5 * (_grid_gain(v_lo) + _grid_gain(v_hi))
        np.testing.assert_allclose(ctl.gain_at(0.5 * (v_lo + v_hi)), want, rtol=1e-9)
    assert not np.allclose(_grid_gain(2.0), _grid_gain(2.5), rtol=1e-3)
    assert not np.allclose(_grid_gain(59.5), _grid_gain(60.0), rtol=1e-4)


def test_steer_request_hand_value_on_a_curved_segment() -> None:
    """One 10 m segment whose heading turns from 0 to 0.1 rad (kappa = 0.01 1/m); the CoG at
    (5, 1) with yaw 0.1: e1 = 1 m, path heading 0.05, e2 = 0.05 rad. With v_x = 10, v_y =
    0.3, r = 0.05: s_dot = (v_x cos e2 - v_y sin e2) / (1 - kappa e1),
    e1_dot = v_y cos e2 + v_x sin e2, e2_dot = r - kappa s_dot, and the request is
    -(K1 e1 + K2 e1_dot + K3 e2 + K4 e2_dot) + delta_ff."""
    c = TrackingController(PARAMS, VEHICLE)
    state = BicycleState(5.0, 1.0, 0.1, 10.0, 0.3, 0.05)
    c.command(state, np.array([[0.0, 0.0], [10.0, 0.0]]), np.array([0.0, 0.1]), 10.0, 0.05)
    d = c.diagnostics
    assert (d.cross_track_error_m, d.heading_error_rad) == (pytest.approx(1.0), pytest.approx(0.05))
    kappa, e1, e2 = 0.01, 1.0, 0.05
    s_dot = (10.0 * math.cos(e2) - 0.3 * math.sin(e2)) / (1.0 - kappa * e1)
    e1_dot = 0.3 * math.cos(e2) + 10.0 * math.sin(e2)
    e2_dot = 0.05 - kappa * s_dot
    k1, k2, k3, k4 = c.gain_at(10.0)
    lf, lr, m, cf, cr, wb = 1.2, 1.6, 1500.0, 80_000.0, 90_000.0, 2.8
    k_us = (m / wb) * (lr / cf - lf / cr)
    ff = kappa * (wb + k_us * 100.0) + k3 * kappa * (-lr + m * lf / (cr * wb) * 100.0)
    want = -(k1 * e1 + k2 * e1_dot + k3 * e2 + k4 * e2_dot) + ff
    assert d.path_curvature_1pm == pytest.approx(kappa)
    assert d.steer_request_rad == pytest.approx(want, rel=1e-12)


def test_saturation_flag_means_the_angle_limit_cut_the_command() -> None:
    """steer_max 0.25 rad, rate 0.5 rad/s, dt 0.5 s: from 0 the rate limit alone stops a
    large request at exactly 0.25 rad, so the angle limit did not cut it."""
    p = dataclasses.replace(PARAMS, steer_max_rad=0.25, steer_rate_max_rps=0.5)
    c = TrackingController(p, VEHICLE)
    path = (np.array([[0.0, 0.0], [10.0, 0.0]]), np.zeros(2))
    c.command(BicycleState(0.0, -20.0, 0.0, 10.0), *path, 10.0, 0.5)
    d = c.diagnostics
    assert d.steer_request_rad > 0.25
    assert (d.steer_rad, d.steer_rate_limited, d.steer_saturated) == (0.25, True, False)


def _speed_loop(vx: float, ref: float, ff: float) -> tuple[TrackingDiagnostics, float]:
    """Two calls at dt 0.05 s; returns the first call's diagnostics and the second's request."""
    c = TrackingController(PARAMS, VEHICLE)
    path = (np.array([[0.0, 0.0], [10.0, 0.0]]), np.zeros(2))
    s = BicycleState(0.0, 0.0, 0.0, vx)
    c.command(s, *path, ref, 0.05, accel_ff_mps2=ff)
    first = c.diagnostics
    c.command(s, *path, ref, 0.05, accel_ff_mps2=ff)
    return first, c.diagnostics.accel_request_mps2


def test_speed_integrator_band_and_anti_windup_hand_values() -> None:
    """kp = 2, ki = 0.5, band 1 m/s, limits [-8, 3.5] m/s^2. The integrator runs only while
    |error| < band and the output is not saturated in the direction the error pushes."""
    # error 0.5, unsaturated: request 1.0, then 1.0 + 0.5 * (0.5 * 0.05)
    first, second = _speed_loop(10.0, 10.5, 0.0)
    assert (first.speed_error_mps, first.accel_request_mps2, first.accel_mps2) == (0.5, 1.0, 1.0)
    assert second == pytest.approx(1.0125, abs=1e-12)
    # error exactly at the band (1.0): frozen, the second request is 2.0 again
    assert _speed_loop(10.0, 11.0, 0.0)[1] == pytest.approx(2.0, abs=1e-12)
    # saturated high (1 + 10 > 3.5) with a positive error: frozen
    first, second = _speed_loop(10.0, 10.5, 10.0)
    assert (first.accel_request_mps2, first.accel_mps2, first.accel_saturated) == (11.0, 3.5, True)
    assert second == pytest.approx(11.0, abs=1e-12)
    # saturated high by the feedforward while the error is negative: it integrates
    first, second = _speed_loop(10.0, 9.5, 10.0)
    assert first.accel_request_mps2 == pytest.approx(9.0, abs=1e-12)
    assert second == pytest.approx(9.0 - 0.0125, abs=1e-12)


def test_lateral_error_model_hand_values() -> None:
    """Default car at 20 m/s: c1 = (C_f + C_r)/m = 113.33, c2 = (C_f l_f - C_r l_r)/m = -32,
    c3 = (C_f l_f - C_r l_r)/I_z = -19.2, c4 = (C_f l_f^2 + C_r l_r^2)/I_z = 138.24;
    B1 = [0, C_f/m, 0, C_f l_f/I_z], B2 = [0, -c2/v - v, 0, -c4/v]."""
    a, b1, b2 = lateral_error_model(VEHICLE, 20.0)
    c1 = 170_000.0 / 1500.0
    want_a = [
        [0.0, 1.0, 0.0, 0.0],
        [0.0, -c1 / 20.0, c1, 32.0 / 20.0],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 19.2 / 20.0, -19.2, -138.24 / 20.0],
    ]
    np.testing.assert_allclose(a, want_a, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b1, [[0.0], [80_000.0 / 1500.0], [0.0], [38.4]], rtol=1e-12)
    np.testing.assert_allclose(b2, [[0.0], [1.6 - 20.0], [0.0], [-138.24 / 20.0]], rtol=1e-12)
    assert a.shape == (4, 4) and b1.shape == b2.shape == (4, 1)
    with pytest.raises(ValueError, match=r"^vx_mps must be"):
        lateral_error_model(VEHICLE, 0.0)


def test_gain_schedule_ends_at_the_max_speed_when_the_step_does_not_divide() -> None:
    """Schedule 2.0 to 3.2 m/s in 0.5 m/s steps: the grid is 2.0, 2.5, 3.0 and then 3.2 (the
    maximum is appended), so 3.1 m/s is halfway between the gains designed at 3.0 and 3.2."""
    p = dataclasses.replace(PARAMS, schedule_min_speed_mps=2.0, schedule_max_speed_mps=3.2)
    ctl = TrackingController(p, VEHICLE)
    want = 0.5 * (_grid_gain(3.0) + _grid_gain(3.2))
    np.testing.assert_allclose(ctl.gain_at(3.1), want, rtol=1e-9)
    np.testing.assert_allclose(ctl.gain_at(3.2), _grid_gain(3.2), rtol=1e-9)


def test_diagnostics_are_zero_after_reset_and_reset_names_steer_rad() -> None:
    ctl = TrackingController(PARAMS, VEHICLE)
    d = ctl.diagnostics
    assert (d.cross_track_error_m, d.heading_error_rad, d.path_curvature_1pm) == (0.0, 0.0, 0.0)
    assert (d.nearest_index, d.steer_request_rad, d.steer_rad) == (0, 0.0, 0.0)
    assert (d.speed_error_mps, d.accel_request_mps2, d.accel_mps2) == (0.0, 0.0, 0.0)
    assert (d.steer_saturated, d.steer_rate_limited, d.accel_saturated) == (False, False, False)
    ctl.reset(0.1)
    assert (ctl.steer_rad, ctl.diagnostics.steer_rad, ctl.diagnostics.nearest_index) == (
        0.1,
        0.1,
        0,
    )
    with pytest.raises(ValueError, match=r"^steer_rad must"):
        ctl.reset(1.0)


def test_lqr_gain_without_a_stabilising_solution_says_so() -> None:
    """An integrator that the input cannot reach (B = 0) but Q weights: the Hamiltonian
    [[0, 0], [-1, 0]] has both eigenvalues at 0, none in the open left half-plane."""
    with pytest.raises(ValueError, match=r"^no stabilising LQR solution \(Hamiltonian"):
        lqr_gain(np.zeros((1, 1)), np.zeros((1, 1)), np.ones((1, 1)), np.ones((1, 1)))
