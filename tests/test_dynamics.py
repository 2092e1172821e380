"""Tests for oapp_sumo.core.dynamics: the dynamic bicycle model and its RK4 integration."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from oapp_sumo.core.dynamics import (
    GRAVITY_MPS2,
    BicycleInput,
    BicycleParams,
    BicycleState,
    derivatives,
    step,
)

DT = 0.05
LINEAR = BicycleParams(tyre_model="linear")
SATURATED = BicycleParams(tyre_model="saturated")


def _simulate(state: BicycleState, steer_of_t, accel: float, t_end: float, params) -> BicycleState:
    n = round(t_end / DT)
    for k in range(n):
        state = step(state, BicycleInput(steer_of_t(k * DT), accel), DT, params)
    return state


def _finite(s: BicycleState) -> bool:
    return all(
        math.isfinite(v) for v in (s.x_m, s.y_m, s.yaw_rad, s.vx_mps, s.vy_mps, s.yaw_rate_rps)
    )


# ----------------------------------------------------------------------------- parameters
def test_default_params_are_a_consistent_understeering_car() -> None:
    p = BicycleParams()
    assert p.wheelbase_m == pytest.approx(2.8)
    k = p.understeer_gradient_rad_per_mps2
    assert k > 0.0
    deg_per_g = math.degrees(k) * GRAVITY_MPS2
    assert 1.0 < deg_per_g < 4.0
    fzf, fzr = p.axle_loads_n
    assert fzf + fzr == pytest.approx(p.mass_kg * GRAVITY_MPS2)
    assert p.dist_cog_to_front_bumper_m > p.lf_m
    assert p.length_m - p.dist_cog_to_front_bumper_m > p.lr_m  # rear overhang > 0


POSITIVE_FIELDS = [
    f.name for f in dataclasses.fields(BicycleParams) if f.name not in ("tyre_model",)
]


@pytest.mark.parametrize("name", POSITIVE_FIELDS)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 0.0, -1.0])
def test_invalid_params_name_the_field(name: str, bad: float) -> None:
    with pytest.raises(ValueError, match=name):
        BicycleParams(**{name: bad})


def test_invalid_tyre_model_and_cross_field_checks() -> None:
    with pytest.raises(ValueError, match="tyre_model"):
        BicycleParams(tyre_model="pacejka")
    with pytest.raises(ValueError, match="dist_cog_to_front_bumper_m"):
        BicycleParams(dist_cog_to_front_bumper_m=1.0)  # behind the front axle
    with pytest.raises(ValueError, match="dist_cog_to_front_bumper_m"):
        BicycleParams(dist_cog_to_front_bumper_m=5.0)  # beyond the car's length
    with pytest.raises(ValueError, match="substep_s"):
        BicycleParams(substep_s=0.05)  # RK4 unstable at the low-speed time constants
    with pytest.raises(ValueError, match="mass_kg"):
        BicycleParams(mass_kg="heavy")  # type: ignore[arg-type]


def test_invalid_state_and_input_name_the_field() -> None:
    with pytest.raises(ValueError, match="vx_mps"):
        BicycleState(0.0, 0.0, 0.0, -0.1)
    with pytest.raises(ValueError, match="yaw_rate_rps"):
        BicycleState(0.0, 0.0, 0.0, 1.0, 0.0, math.nan)
    with pytest.raises(ValueError, match="x_m"):
        BicycleState(math.inf, 0.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="steer_rad"):
        BicycleInput(math.nan, 0.0)
    with pytest.raises(ValueError, match="steer_rad"):
        BicycleInput(2.0, 0.0)
    with pytest.raises(ValueError, match="accel_mps2"):
        BicycleInput(0.0, math.inf)
    with pytest.raises(ValueError, match="dt_s"):
        step(BicycleState(0.0, 0.0, 0.0, 1.0), BicycleInput(), -0.1, LINEAR)
    with pytest.raises(ValueError, match="dt_s"):
        step(BicycleState(0.0, 0.0, 0.0, 1.0), BicycleInput(), math.nan, LINEAR)


def test_dataclasses_are_frozen() -> None:
    s = BicycleState(0.0, 0.0, 0.0, 1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.x_m = 1.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        LINEAR.mass_kg = 1.0  # type: ignore[misc]


@given(
    st.floats(min_value=0.0, max_value=60.0),
    st.floats(min_value=-10.0, max_value=10.0),
)
def test_sideslip_and_speed(vx: float, vy: float) -> None:
    s = BicycleState(0.0, 0.0, 0.0, vx, vy, 0.0)
    assert s.sideslip_rad == math.atan2(vy, vx)
    assert s.speed_mps == pytest.approx(math.hypot(vx, vy))


# ----------------------------------------------------------------------------- behaviour
@pytest.mark.parametrize("params", [LINEAR, SATURATED])
def test_zero_steering_keeps_a_straight_line(params: BicycleParams) -> None:
    s = _simulate(BicycleState(0.0, 0.0, 0.0, 30.0), lambda t: 0.0, 0.0, 10.0, params)
    assert s.x_m == pytest.approx(300.0, abs=1e-9)
    assert abs(s.y_m) < 1e-9
    assert abs(s.yaw_rad) < 1e-9
    assert abs(s.vy_mps) < 1e-9
    assert abs(s.yaw_rate_rps) < 1e-9
    assert s.vx_mps == pytest.approx(30.0, abs=1e-12)


def test_straight_line_at_any_heading() -> None:
    yaw = 2.5
    s = _simulate(BicycleState(5.0, -3.0, yaw, 25.0), lambda t: 0.0, 1.0, 4.0, LINEAR)
    dist = 25.0 * 4.0 + 0.5 * 1.0 * 4.0**2
    assert s.x_m == pytest.approx(5.0 + dist * math.cos(yaw), abs=1e-9)
    assert s.y_m == pytest.approx(-3.0 + dist * math.sin(yaw), abs=1e-9)
    assert s.yaw_rad == pytest.approx(yaw, abs=1e-12)
    assert s.vx_mps == pytest.approx(29.0, abs=1e-9)


@pytest.mark.parametrize("vx", [10.0, 20.0, 30.0])
@pytest.mark.parametrize("steer", [0.004, -0.008])
def test_steady_state_yaw_rate_gain_matches_linear_bicycle(vx: float, steer: float) -> None:
    s = _simulate(BicycleState(0.0, 0.0, 0.0, vx), lambda t: steer, 0.0, 8.0, LINEAR)
    expected = s.vx_mps / (
        LINEAR.wheelbase_m + LINEAR.understeer_gradient_rad_per_mps2 * s.vx_mps**2
    )
    assert expected == pytest.approx(LINEAR.steady_state_yaw_rate_gain(s.vx_mps))
    assert s.yaw_rate_rps / steer == pytest.approx(expected, rel=0.02)
    # and the transient has settled: yaw acceleration ~ 0
    assert abs(derivatives(s, BicycleInput(steer, 0.0), LINEAR)[5]) < 1e-4


def test_understeer_reduces_yaw_gain_below_kinematic() -> None:
    s = _simulate(BicycleState(0.0, 0.0, 0.0, 30.0), lambda t: 0.005, 0.0, 6.0, LINEAR)
    assert s.yaw_rate_rps < s.vx_mps * 0.005 / LINEAR.wheelbase_m
    # high-speed steady turn: the rear slides out less than the path turns, sideslip < 0
    assert s.sideslip_rad < 0.0


def _sine_steer(t: float) -> float:
    return math.radians(2.0) * math.sin(2.0 * math.pi * 0.5 * t)


def _sine_manoeuvre(params: BicycleParams, substep_s: float) -> BicycleState:
    start = BicycleState(0.0, 0.0, 0.0, 25.0)
    return _simulate(start, _sine_steer, 0.3, 5.0, dataclasses.replace(params, substep_s=substep_s))


# Measured: halving the 5 ms sub-step moves the end of the 5 s sine manoeuvre by 0.9e-9 m
# (linear tyres) and 1.5e-9 m (saturated), its yaw by 6e-12 and 3e-12 rad. RK4's global error
# is O(h^4); the bounds are a small factor above what it gives, so a first- or second-order
# slip in the scheme (wrong weights, a stage built from the wrong slope) fails by far.
HALVING_POSITION_BOUND_M = 5e-9
HALVING_YAW_BOUND_RAD = 3e-11


@pytest.mark.parametrize("params", [LINEAR, SATURATED])
def test_halving_substep_changes_sine_manoeuvre_by_rk4_error_only(params: BicycleParams) -> None:
    a = _sine_manoeuvre(params, 0.005)
    b = _sine_manoeuvre(params, 0.0025)
    assert math.hypot(a.x_m - b.x_m, a.y_m - b.y_m) < HALVING_POSITION_BOUND_M
    assert abs(a.yaw_rad - b.yaw_rad) < HALVING_YAW_BOUND_RAD
    assert abs(a.y_m) > 0.5  # the manoeuvre did something


@pytest.mark.parametrize("params", [LINEAR, SATURATED])
def test_rk4_converges_with_fourth_order(params: BicycleParams) -> None:
    """Halving h divides the change of the end state by ~2^4 = 16 (measured 16.5-16.9)."""
    s1, s2, s3 = (_sine_manoeuvre(params, h) for h in (0.01, 0.005, 0.0025))
    for get in (
        lambda s: np.array([s.x_m, s.y_m]),
        lambda s: np.array([s.vy_mps]),
        lambda s: np.array([s.yaw_rate_rps]),
    ):
        d_coarse = np.linalg.norm(get(s1) - get(s2))
        d_fine = np.linalg.norm(get(s2) - get(s3))
        assert 12.0 < d_coarse / d_fine < 22.0, (d_coarse, d_fine)


def test_outer_step_need_not_be_a_multiple_of_the_substep() -> None:
    start = BicycleState(0.0, 0.0, 0.0, 20.0, 0.1, 0.05)
    u = BicycleInput(0.02, 0.5)
    coarse = step(start, u, 0.0123, LINEAR)
    fine = step(start, u, 0.0123, dataclasses.replace(LINEAR, substep_s=1e-4))
    for name in ("x_m", "y_m", "yaw_rad", "vx_mps", "vy_mps", "yaw_rate_rps"):
        assert getattr(coarse, name) == pytest.approx(getattr(fine, name), abs=1e-9)
    # two half steps equal one whole step when both are multiples of the sub-step
    two = step(step(start, u, 0.05, LINEAR), u, 0.05, LINEAR)
    one = step(start, u, 0.1, LINEAR)
    assert two.x_m == pytest.approx(one.x_m, abs=1e-9)
    assert two.yaw_rate_rps == pytest.approx(one.yaw_rate_rps, abs=1e-9)
    assert step(start, u, 0.0, LINEAR) == start


def test_step_is_pure() -> None:
    start = BicycleState(1.0, 2.0, 0.3, 15.0, 0.2, 0.1)
    u = BicycleInput(0.05, -1.0)
    assert step(start, u, DT, SATURATED) == step(start, u, DT, SATURATED)
    assert start == BicycleState(1.0, 2.0, 0.3, 15.0, 0.2, 0.1)


def test_saturated_tyres_limit_lateral_acceleration() -> None:
    steer = math.radians(8.0)
    s = BicycleState(0.0, 0.0, 0.0, 30.0)
    peak = 0.0
    for _ in range(round(1.5 / DT)):
        u = BicycleInput(steer, 0.0)
        s = step(s, u, DT, SATURATED)
        ay = derivatives(s, u, SATURATED)[4] + s.vx_mps * s.yaw_rate_rps
        peak = max(peak, abs(ay))
    assert peak <= SATURATED.friction_mu * GRAVITY_MPS2 * 1.01
    # the linear model would ask for far more than the road can give
    lin = LINEAR.steady_state_yaw_rate_gain(30.0) * steer * 30.0
    assert lin > 2.0 * GRAVITY_MPS2


# ----------------------------------------------------------------------------- low speed
def test_brake_to_standstill_straight_stops_at_the_exact_distance() -> None:
    s = BicycleState(0.0, 0.0, 0.0, 5.0)
    for _ in range(40):
        s = step(s, BicycleInput(0.0, -4.0), DT, SATURATED)
    assert s.vx_mps == 0.0
    assert s.x_m == pytest.approx(5.0**2 / (2 * 4.0), abs=1e-9)
    again = step(s, BicycleInput(0.2, -4.0), 1.0, SATURATED)
    assert again == s  # at rest and braking: stays put


@given(
    v0=st.floats(min_value=0.0, max_value=5.0),
    steer=st.floats(min_value=-0.6, max_value=0.6),
    decel=st.floats(min_value=0.3, max_value=10.0),
    vy0=st.floats(min_value=-0.5, max_value=0.5),
    r0=st.floats(min_value=-0.5, max_value=0.5),
    tyres=st.sampled_from(["linear", "saturated"]),
)
@settings(max_examples=60, deadline=None)
@example(v0=2.0, steer=-0.25, decel=1.0, vy0=-0.5, r0=-0.5, tyres="linear")
def test_braking_to_standstill_with_steering_never_blows_up(
    v0: float, steer: float, decel: float, vy0: float, r0: float, tyres: str
) -> None:
    params = LINEAR if tyres == "linear" else SATURATED
    s = s0 = BicycleState(0.0, 0.0, 0.0, v0, vy0 if v0 > 0 else 0.0, r0 if v0 > 0 else 0.0)
    u = BicycleInput(steer, -decel)
    t_stop = v0 / decel
    for _ in range(round((t_stop + 0.5) / DT)):
        s = step(s, u, DT, params)
        assert _finite(s)
        assert s.vx_mps >= 0.0
        assert abs(s.sideslip_rad) < math.pi / 2
    assert s.vx_mps == 0.0
    assert s.vy_mps == 0.0
    assert s.yaw_rate_rps == 0.0
    # distance travelled: the body-x speed brakes to 0, the CoG's speed exceeds it by the
    # sideslip factor (kinematic β = atan(l_r tan δ / L) at low speed); the initial lateral
    # speed adds to the start speed (v0=2, vy0=-0.5, δ=-0.25, b=1 went 2.22 m > 2.17 m)
    slip = math.hypot(1.0, params.lr_m * math.tan(abs(steer)) / params.wheelbase_m)
    v_start = math.hypot(v0, s0.vy_mps)
    assert math.hypot(s.x_m, s.y_m) <= 1.05 * slip * v_start**2 / (2 * decel) + 0.05


@given(
    v0=st.floats(min_value=0.0, max_value=4.0),
    steer=st.floats(min_value=-0.6, max_value=0.6),
    accel=st.floats(min_value=-8.0, max_value=4.0),
    steer2=st.floats(min_value=-0.6, max_value=0.6),
)
@settings(max_examples=60, deadline=None)
def test_low_speed_inputs_stay_finite(v0: float, steer: float, accel: float, steer2: float) -> None:
    s = BicycleState(0.0, 0.0, 0.0, v0)
    for k in range(60):
        u = BicycleInput(steer if k % 20 < 10 else steer2, accel if k < 30 else -accel)
        s = step(s, u, DT, SATURATED)
        assert _finite(s)
        assert s.vx_mps >= 0.0


def test_kinematic_fallback_matches_kinematic_bicycle() -> None:
    p = SATURATED
    steer = 0.3
    vx = 0.5 * p.kinematic_below_mps * 0.9  # purely kinematic
    s = _simulate(BicycleState(0.0, 0.0, 0.0, vx), lambda t: steer, 0.0, 2.0, p)
    assert s.vx_mps == pytest.approx(vx, abs=1e-12)
    assert s.yaw_rate_rps == pytest.approx(vx * math.tan(steer) / p.wheelbase_m, rel=1e-6)
    assert s.sideslip_rad == pytest.approx(
        math.atan(p.lr_m * math.tan(steer) / p.wheelbase_m), rel=1e-6
    )
    # a full circle closes on itself: radius L / (tan δ cos β) around the CoG
    beta = s.sideslip_rad
    radius = p.wheelbase_m / (math.tan(steer) * math.cos(beta))
    period = 2 * math.pi / s.yaw_rate_rps
    t_end = round(period / DT) * DT
    s0 = BicycleState(0.0, 0.0, 0.0, s.vx_mps, s.vy_mps, s.yaw_rate_rps)
    end = _simulate(s0, lambda t: steer, 0.0, t_end, p)
    drift = math.hypot(end.x_m, end.y_m)
    assert drift < 0.01 * radius + s.speed_mps * DT


def test_starting_from_standstill() -> None:
    s = _simulate(BicycleState(0.0, 0.0, 0.0, 0.0), lambda t: 0.1, 2.0, 3.0, SATURATED)
    assert s.vx_mps == pytest.approx(6.0, abs=0.1)  # cornering drag takes a little
    assert s.x_m > 5.0
    assert s.y_m > 0.0  # turned left


def test_blend_is_continuous_across_the_band() -> None:
    p = SATURATED
    u = BicycleInput(0.1, 0.5)
    for v in (0.5 * p.kinematic_below_mps, p.kinematic_below_mps):
        vy = v * p.lr_m * math.tan(0.1) / p.wheelbase_m
        r = v * math.tan(0.1) / p.wheelbase_m
        lo = derivatives(BicycleState(0.0, 0.0, 0.0, v - 1e-7, vy, r), u, p)
        hi = derivatives(BicycleState(0.0, 0.0, 0.0, v + 1e-7, vy, r), u, p)
        for a, b in zip(lo, hi, strict=True):
            assert a == pytest.approx(b, abs=1e-4)


def _slopes_at(v: float, state_at, u: BicycleInput, p: BicycleParams, e: float):
    """One-sided finite-difference slopes d(derivatives)/dv_x just below and above ``v``."""
    f = [np.array(derivatives(state_at(v + k * e), u, p)) for k in (-2, -1, 1, 2)]
    return (f[1] - f[0]) / e, (f[3] - f[2]) / e


def test_blend_weight_is_c1_at_both_ends_of_the_band() -> None:
    """The smoothstep weight has zero slope at v_lo and at kinematic_below_mps, so the state
    derivative's slope in v_x does not jump there (a linear ramp would make it jump by
    (f_dynamic - f_kinematic) / band, here > 100 in v̇_y)."""
    p = SATURATED
    u = BicycleInput(0.1, 0.5)

    def state_at(v: float) -> BicycleState:  # off the no-slip values: f_dyn != f_kin
        return BicycleState(0.0, 0.0, 0.0, v, 0.05, 0.02)

    e = 1e-5
    for v in (0.5 * p.kinematic_below_mps, p.kinematic_below_mps):
        below, above = _slopes_at(v, state_at, u, p, e)
        # the two sides are 3e away from each other: a smooth derivative moves by O(e) there
        jump = np.abs(above - below)
        scale = 1.0 + np.abs(below) + np.abs(above)
        assert np.all(jump < 1e-2 * scale), (v, below, above)
        # and the blend really mixes two different models across the band
        mid = derivatives(state_at(0.75 * p.kinematic_below_mps), u, p)
        kin = derivatives(state_at(0.5 * p.kinematic_below_mps - 1e-3), u, p)
        assert abs(mid[4] - kin[4]) > 1.0


# ------------------------------------------- gaps found by mutation testing (docs/testing.md)
def test_cross_field_limits_are_inclusive_where_documented() -> None:
    """The front bumper may sit on the front axle (>= lf_m) but not at the car's length
    (< length_m); substep_s may equal its RK4 limit 1.5 * min(tau_y, tau_r)."""
    assert BicycleParams(dist_cog_to_front_bumper_m=1.2).dist_cog_to_front_bumper_m == 1.2
    with pytest.raises(ValueError, match=r"^dist_cog_to_front_bumper_m=4\.5 must be < length_m"):
        BicycleParams(dist_cog_to_front_bumper_m=4.5)
    limit = 1.5 * min(BicycleParams().lateral_time_constants_s)
    assert BicycleParams(substep_s=limit).substep_s == limit
    with pytest.raises(ValueError, match=r"^substep_s="):
        BicycleParams(substep_s=math.nextafter(limit, 1.0))


def test_step_error_names_dt_s() -> None:
    with pytest.raises(ValueError, match=r"^dt_s must be finite and >= 0"):
        step(BicycleState(0.0, 0.0, 0.0, 1.0), BicycleInput(), -0.1, LINEAR)


def test_very_hard_braking_below_v_lo_stops_at_the_exact_distance() -> None:
    """0.4 m/s at -100 m/s^2 (below v_lo = 1 m/s, purely kinematic): the sub-step is cut at
    the stopping time 4 ms, so the car stops at v^2 / (2 |a|) = 0.8 mm, not overshooting in
    one 5 ms sub-step (which would end at 0.75 mm)."""
    s = step(BicycleState(0.0, 0.0, 0.0, 0.4), BicycleInput(0.0, -100.0), 0.1, LINEAR)
    assert s.x_m == pytest.approx(0.0008, abs=1e-15)
    assert (s.vx_mps, s.vy_mps, s.yaw_rate_rps) == (0.0, 0.0, 0.0)


def test_at_rest_without_drive_stays_at_rest_and_gentle_drive_moves_off() -> None:
    """vx = 0 and accel <= 0: the state stays at rest (lateral motion zeroed); any accel > 0
    drives off: 0.5 m/s^2 for 0.2 s gives 0.1 m/s and 1 cm."""
    rest = step(BicycleState(1.0, 2.0, 0.3, 0.0, 0.5, 0.2), BicycleInput(0.0, 0.0), 0.1, LINEAR)
    assert (rest.x_m, rest.y_m) == (1.0, 2.0)
    assert rest.yaw_rad == pytest.approx(0.3, abs=1e-15)  # wrapped into (-pi, pi]
    assert (rest.vx_mps, rest.vy_mps, rest.yaw_rate_rps) == (0.0, 0.0, 0.0)
    off = step(BicycleState(0.0, 0.0, 0.0, 0.0), BicycleInput(0.0, 0.5), 0.2, LINEAR)
    assert off.vx_mps == pytest.approx(0.1, abs=1e-12)
    assert off.x_m == pytest.approx(0.01, abs=1e-12)


# Hand values of the right-hand side, eqs. (1)-(9), for the default car: m = 1500 kg,
# I_z = 2500 kg m^2, l_f = 1.2 m, l_r = 1.6 m (L = 2.8 m), C_f = 80 kN/rad, C_r = 90 kN/rad,
# kinematic_below_mps = 2 (v_lo = 1 m/s). Each case has psi, v_y, r, delta != 0 and the
# terms of different sizes, so a changed sign, operand or constant moves some component.
M, IZ, LF, LR, CF, CR = 1500.0, 2500.0, 1.2, 1.6, 80_000.0, 90_000.0
TAU_Y = M * 1.0 / (CF + CR)  # eq. (9) at v_lo = 1 m/s: 8.82e-3 s
TAU_R = IZ * 1.0 / (CF * LF**2 + CR * LR**2)  # 2500 / 345600 = 7.23e-3 s


def _dynamic_rhs(vx, vy, r, delta, accel, fyf, fyr):
    """Eqs. (4)-(6) for given axle forces."""
    return (
        accel + r * vy - fyf * math.sin(delta) / M,
        -r * vx + (fyf * math.cos(delta) + fyr) / M,
        (LF * fyf * math.cos(delta) - LR * fyr) / IZ,
    )


def test_derivatives_hand_values_dynamic_linear_tyres() -> None:
    """v_x = 10 m/s >= 2 m/s: purely dynamic. alpha_f = 0.05 - atan((0.3 + 1.2 * 0.1) / 10),
    alpha_r = -atan((0.3 - 1.6 * 0.1) / 10), F = C alpha; position rates rotate the body
    velocity by psi = 0.5 rad."""
    vx, vy, r, psi, delta, accel = 10.0, 0.3, 0.1, 0.5, 0.05, 1.0
    alpha_f = 0.05 - math.atan(0.042)
    alpha_r = -math.atan(0.014)
    dvx, dvy, dr = _dynamic_rhs(vx, vy, r, delta, accel, CF * alpha_f, CR * alpha_r)
    got = derivatives(BicycleState(3.0, 4.0, psi, vx, vy, r), BicycleInput(delta, accel), LINEAR)
    want = (
        10.0 * math.cos(0.5) - 0.3 * math.sin(0.5),
        10.0 * math.sin(0.5) + 0.3 * math.cos(0.5),
        0.1,
        dvx,
        dvy,
        dr,
    )
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)
    # the magnitudes, for a reader: F_yf = 80e3 * 0.00802 = 641.6 N, F_yr = -1260 N
    assert CF * alpha_f == pytest.approx(641.6, abs=0.5)
    assert CR * alpha_r == pytest.approx(-1259.9, abs=0.5)


def test_derivatives_hand_values_dynamic_saturated_tyres() -> None:
    """Saturated tyres, eq. (3'), at a large slip: F = mu F_z tanh(C alpha / (mu F_z)) with
    F_zf = m g l_r / L = 8406 N, F_zr = m g l_f / L = 6304 N, here with mu = 0.6."""
    p = BicycleParams(tyre_model="saturated", friction_mu=0.6)
    vx, vy, r, psi, delta, accel = 8.0, -0.4, 0.3, -1.0, 0.15, -2.0
    fmax_f = 0.6 * 1500.0 * GRAVITY_MPS2 * 1.6 / 2.8
    fmax_r = 0.6 * 1500.0 * GRAVITY_MPS2 * 1.2 / 2.8
    alpha_f = 0.15 - math.atan((-0.4 + 1.2 * 0.3) / 8.0)
    alpha_r = -math.atan((-0.4 - 1.6 * 0.3) / 8.0)
    fyf = fmax_f * math.tanh(CF * alpha_f / fmax_f)
    fyr = fmax_r * math.tanh(CR * alpha_r / fmax_r)
    assert 0.8 * fmax_f < fyf < fmax_f  # well into the saturation, far from C alpha
    dvx, dvy, dr = _dynamic_rhs(vx, vy, r, delta, accel, fyf, fyr)
    got = derivatives(BicycleState(0.0, 0.0, psi, vx, vy, r), BicycleInput(delta, accel), p)
    want = (
        8.0 * math.cos(-1.0) + 0.4 * math.sin(-1.0),
        8.0 * math.sin(-1.0) - 0.4 * math.cos(-1.0),
        0.3,
        dvx,
        dvy,
        dr,
    )
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_derivatives_hand_values_kinematic_below_v_lo() -> None:
    """v_x = 0.8 m/s < v_lo = 1 m/s: purely kinematic, eqs. (8)-(9): dv_x/dt = a,
    r_kin = v_x tan(delta) / L, v_y,kin = l_r r_kin, relaxing with tau_y, tau_r."""
    vx, vy, r, psi, delta, accel = 0.8, 0.05, -0.02, 2.0, 0.25, 0.7
    r_kin = 0.8 * math.tan(0.25) / 2.8
    got = derivatives(BicycleState(0.0, 0.0, psi, vx, vy, r), BicycleInput(delta, accel), SATURATED)
    want = (
        0.8 * math.cos(2.0) - 0.05 * math.sin(2.0),
        0.8 * math.sin(2.0) + 0.05 * math.cos(2.0),
        -0.02,
        0.7,
        (1.6 * r_kin - 0.05) / TAU_Y,
        (r_kin + 0.02) / TAU_R,
    )
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_derivatives_hand_values_in_the_blend_band() -> None:
    """v_x = 1.25 m/s: u = (1.25 - 1) / (2 - 1) = 0.25, w = u^2 (3 - 2u) = 0.15625; the rates
    are w f_dynamic + (1 - w) f_kinematic (linear tyres, slip denominators v_x itself)."""
    vx, vy, r, delta, accel = 1.25, 0.1, 0.05, 0.1, 0.4
    w = 0.15625
    alpha_f = 0.1 - math.atan((0.1 + 1.2 * 0.05) / 1.25)
    alpha_r = -math.atan((0.1 - 1.6 * 0.05) / 1.25)
    dyn = _dynamic_rhs(vx, vy, r, delta, accel, CF * alpha_f, CR * alpha_r)
    r_kin = 1.25 * math.tan(0.1) / 2.8
    kin = (0.4, (1.6 * r_kin - 0.1) / TAU_Y, (r_kin - 0.05) / TAU_R)
    got = derivatives(BicycleState(0.0, 0.0, 0.0, vx, vy, r), BicycleInput(delta, accel), LINEAR)
    want = (1.25, 0.1, 0.05, *(w * d + (1.0 - w) * k for d, k in zip(dyn, kin, strict=True)))
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_blend_band_width_scales_the_weight() -> None:
    """kinematic_below_mps = 4: v_lo = 2, the band is 2 m/s wide, so v_x = 2.5 m/s gives
    u = 0.5 / 2 = 0.25 and w = 0.15625 (a band of 1 m/s, the default, hides u * band vs
    u / band); tau_y = 1500 * 2 / 170e3 s, tau_r = 2500 * 2 / 345600 s."""
    p = BicycleParams(tyre_model="linear", kinematic_below_mps=4.0)
    vx, vy, r, delta, accel = 2.5, 0.1, 0.05, 0.1, 0.4
    w = 0.15625
    alpha_f = 0.1 - math.atan((0.1 + 1.2 * 0.05) / 2.5)
    alpha_r = -math.atan((0.1 - 1.6 * 0.05) / 2.5)
    dyn = _dynamic_rhs(vx, vy, r, delta, accel, CF * alpha_f, CR * alpha_r)
    r_kin = 2.5 * math.tan(0.1) / 2.8
    kin = (0.4, (1.6 * r_kin - 0.1) / (2.0 * TAU_Y), (r_kin - 0.05) / (2.0 * TAU_R))
    got = derivatives(BicycleState(0.0, 0.0, 0.0, vx, vy, r), BicycleInput(delta, accel), p)
    want = (2.5, 0.1, 0.05, *(w * d + (1.0 - w) * k for d, k in zip(dyn, kin, strict=True)))
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_steering_of_exactly_a_right_angle_is_refused() -> None:
    with pytest.raises(ValueError, match=r"^steer_rad must satisfy \|steer_rad\| < pi/2"):
        BicycleInput(steer_rad=0.5 * math.pi)
    with pytest.raises(ValueError, match=r"^steer_rad must satisfy"):
        BicycleInput(steer_rad=-0.5 * math.pi)


def test_yaw_just_above_pi_wraps_to_plus_pi() -> None:
    """The wrap gives (-pi, pi]: for the float just above pi, pi - (pi - psi) % 2 pi rounds
    to -pi, which the second line moves to +pi."""
    s = step(BicycleState(0.0, 0.0, math.nextafter(math.pi, 4.0), 0.0), BicycleInput(), 0.0, LINEAR)
    assert s.yaw_rad == math.pi
    s = step(BicycleState(0.0, 0.0, -math.pi, 0.0), BicycleInput(), 0.0, LINEAR)
    assert s.yaw_rad == math.pi


def test_braking_through_zero_from_above_the_kinematic_band_stops_without_reversing() -> None:
    """1.5 m/s (above v_lo = 1 m/s) at -1000 m/s^2 stops within one 5 ms sub-step: the step
    is cut at t = 1.5 / 1000 = 1.5 ms, so the car stops after v0^2 / (2|a|) = 1.125 mm,
    straight ahead, at rest (it used to integrate the whole sub-step: x = -5 mm)."""
    out = step(
        BicycleState(0.0, 0.0, 0.0, 1.5),
        BicycleInput(0.0, -1000.0),
        0.005,
        BicycleParams(),
    )
    assert out.x_m == pytest.approx(1.5**2 / 2000.0, rel=1e-9)
    assert out.y_m == 0.0 and out.vx_mps == 0.0 and out.vy_mps == 0.0
    assert out.yaw_rate_rps == 0.0
