"""Tests for oapp_sumo.core.oapp: alpha weights, alpha2 treatment, reweighting, speed reference."""

import math
import struct

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from oapp_sumo.core.oapp import (
    Alpha2Filter,
    SpeedRefParams,
    alpha2_smooth,
    alpha_weights,
    reweight_forces,
    speed_command,
    speed_reference,
)
from oapp_sumo.core.rss import RSSParams, rss_state

gaps = st.floats(-10.0, 1e4)
sigmas = st.floats(0.0, 500.0)


# --- alpha weights -----------------------------------------------------------------------------


@given(gx=gaps, gy=gaps, sx=sigmas, sy=sigmas)
def test_alpha_ranges(gx, gy, sx, sy):
    a1, a2 = alpha_weights(gx, gy, sx, sy)
    assert 0.0 < a1 <= 1.5
    assert 0.0 <= a2 <= 1.0


@given(sigma=st.floats(0.1, 500.0))
def test_alpha1_is_one_at_safe_distance(sigma):
    a1, a2 = alpha_weights(sigma, sigma, sigma, sigma)
    assert abs(a1 - 1.0) <= 1e-12
    assert abs(a2 - 1.0) <= 1e-12


@given(g1=gaps, g2=gaps, sigma=st.floats(0.1, 500.0))
def test_alpha1_monotone_decreasing(g1, g2, sigma):
    lo, hi = sorted((g1, g2))
    a_lo, _ = alpha_weights(lo, 0.0, sigma, 1.0)
    a_hi, _ = alpha_weights(hi, 0.0, sigma, 1.0)
    assert a_hi <= a_lo
    if max(lo, 0.0) + 1e-6 * sigma < hi <= 10 * sigma:  # strict where resolvable
        assert a_hi < a_lo


def test_alpha_limits_clipping_and_floor():
    assert alpha_weights(0.0, 0.0, 10.0, 1.0) == pytest.approx((1.5, 0.5))
    assert alpha_weights(-3.0, -1.0, 10.0, 1.0) == alpha_weights(0.0, 0.0, 10.0, 1.0)
    assert alpha_weights(0.05, 0.05, 0.0, 0.0) == alpha_weights(0.05, 0.05, 0.1, 0.1)
    assert alpha_weights(1.0, 1.0, 0.0, 0.0, sigma_min_m=0.5) == pytest.approx((1 - 0.5, 0.5))
    with pytest.raises(ValueError, match="sigma_min_m"):
        alpha_weights(1.0, 1.0, 1.0, 1.0, sigma_min_m=0.0)
    with pytest.raises(ValueError, match="gap_y_m"):
        alpha_weights(1.0, math.nan, 1.0, 1.0)


def test_alpha_broadcasting():
    a1, a2 = alpha_weights(np.array([0.0, 10.0, 20.0]), 1.0, 10.0, np.array([[1.0], [2.0]]))
    assert a1.shape == a2.shape == (2, 3)
    assert isinstance(alpha_weights(1.0, 1.0, 1.0, 1.0)[0], float)


def test_raw_alpha2_jumps_at_safe_distance():
    _, below = alpha_weights(0.0, 2.0 - 1e-9, 1.0, 2.0)
    _, at = alpha_weights(0.0, 2.0, 1.0, 2.0)
    assert below < 1e-6 and at == pytest.approx(1.0)


def test_paper_emergence_check_alpha1():
    """Ego X=10 m at 30 m/s, brown car X=115 m at 27 m/s, detected at T=13.96 s.

    Assumption: both cars 4.5 m long, so the bumper gap is the centre gap minus 4.5 m (58.62 m).
    """
    t = 13.96
    ego_x, ob_x = 10.0 + 30.0 * t, 115.0 + 27.0 * t
    s = rss_state(ego_x, 30.0, 0.0, 0.0, ob_x, 27.0, 3.5, 0.0, ego_length_m=4.5,
                  ego_width_m=1.8, ob_length_m=4.5, ob_width_m=1.8,
                  params=RSSParams(response_time_s=1.0))  # fmt: skip
    assert s.gap_x_m == pytest.approx(58.62, abs=1e-9)
    assert s.sigma_x_m == pytest.approx(126.469, abs=1e-3)
    a1, _ = alpha_weights(s.gap_x_m, s.gap_y_m, s.sigma_x_m, s.sigma_y_m)
    assert a1 == pytest.approx(1.313, abs=5e-4)


# --- alpha2 treatment --------------------------------------------------------------------------


@given(
    raws=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=60),
    dt=st.floats(0.01, 0.2),
    rate=st.floats(0.1, 10.0),
)
def test_alpha2_filter_rate_limited(raws, dt, rate):
    f = Alpha2Filter(max_rate_per_s=rate)
    out = [f.update(["ob"], [r], dt)[0] for r in raws]
    assert out[0] == raws[0]
    steps = np.abs(np.diff(out))
    assert np.all(steps <= rate * dt + 1e-12)
    assert all(0.0 <= o <= 1.0 for o in out)


@given(start=st.floats(0.0, 1.0), target=st.floats(0.0, 1.0), dt=st.floats(0.01, 0.2))
def test_alpha2_filter_converges(start, target, dt):
    f = Alpha2Filter(max_rate_per_s=2.0)
    f.update(["ob"], [start], dt)
    n = math.ceil(abs(target - start) / (2.0 * dt)) + 1
    for _ in range(n):
        last = f.update(["ob"], [target], dt)[0]
    assert last == target


def test_alpha2_filter_ids():
    f = Alpha2Filter(max_rate_per_s=2.0)
    np.testing.assert_allclose(f.update(["a", "b"], [0.0, 1.0], 0.1), [0.0, 1.0])
    # a and b are limited; new id c starts at its raw value
    np.testing.assert_allclose(f.update(["b", "a", "c"], [0.0, 1.0, 0.7], 0.1), [0.8, 0.2, 0.7])
    f.update(["c"], [0.7], 0.1)  # a forgotten
    np.testing.assert_allclose(f.update(["a"], [1.0], 0.1), [1.0])
    f.reset()
    np.testing.assert_allclose(f.update(["c"], [0.0], 0.1), [0.0])
    with pytest.raises(ValueError, match="ids"):
        f.update(["a", "b"], [0.0], 0.1)
    with pytest.raises(ValueError, match="unique"):
        f.update(["a", "a"], [0.0, 0.0], 0.1)
    with pytest.raises(ValueError, match="max_rate_per_s"):
        Alpha2Filter(max_rate_per_s=0.0)


def test_alpha2_smooth_continuous_and_close_to_raw_away_from_jump():
    sigma = 2.0
    gy = np.linspace(0.0, 5 * sigma, 20001)
    smooth = alpha2_smooth(gy, sigma, blend_width=0.1)
    assert np.all((smooth >= 0.0) & (smooth <= 1.0))
    assert np.max(np.abs(np.diff(smooth))) < 0.01  # raw jumps by ~1 on this grid
    _, raw = alpha_weights(0.0, gy, 1.0, sigma)
    far = np.abs(gy / sigma - 1.0) > 0.5
    np.testing.assert_allclose(smooth[far], raw[far], atol=1e-3)
    with pytest.raises(ValueError, match="blend_width"):
        alpha2_smooth(1.0, 1.0, blend_width=0.0)


# --- reweighting -------------------------------------------------------------------------------


@given(
    fx=st.lists(st.floats(-1e3, 1e3), min_size=1, max_size=8),
    data=st.data(),
)
def test_reweight_only_emerged(fx, data):
    n = len(fx)
    fy = data.draw(st.lists(st.floats(-1e3, 1e3), min_size=n, max_size=n))
    emerged = np.array(data.draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    a1 = np.full(n, 1.3)
    a2 = np.full(n, 0.4)
    nx, ny = reweight_forces(fx, fy, emerged, a1, a2)
    fx, fy = np.array(fx), np.array(fy)
    np.testing.assert_array_equal(nx[~emerged], fx[~emerged])
    np.testing.assert_array_equal(ny[~emerged], fy[~emerged])
    np.testing.assert_allclose(nx[emerged], 1.3 * fx[emerged])
    np.testing.assert_allclose(ny[emerged], 0.4 * fy[emerged])


def test_reweight_broadcasts_scalar_alpha():
    nx, ny = reweight_forces([1.0, 2.0], [3.0, 4.0], [True, False], 2.0, 0.5)
    np.testing.assert_array_equal(nx, [2.0, 2.0])
    np.testing.assert_array_equal(ny, [1.5, 4.0])


# --- speed reference ---------------------------------------------------------------------------


@st.composite
def speed_params(draw):
    return SpeedRefParams(
        virtual_mass=draw(st.floats(0.01, 100.0)),
        criterion_force=draw(st.floats(0.0, 100.0)),
        brake_max_mps2=draw(st.floats(0.5, 10.0)),
        accel_max_mps2=draw(st.floats(0.5, 5.0)),
        friction_mu=draw(st.floats(0.1, 1.2)),
        speed_limit_mps=draw(st.floats(1.0, 50.0)),
        curvature_eps_1pm=draw(st.floats(1e-6, 1e-2)),
        sample_time_s=draw(st.floats(0.01, 1.0)),
    )


@given(
    p=speed_params(),
    fx=st.floats(-1e6, 1e6),
    v=st.floats(0.0, 80.0),
    kappa=st.floats(-1.0, 1.0),
)
def test_speed_reference_bounds(p, fx, v, kappa):
    r = speed_command(fx, v, kappa, p)
    assert math.isfinite(r.v_ref_mps) and r.v_ref_mps >= 0.0
    assert r.v_ref_mps <= p.speed_limit_mps
    assert -p.brake_max_mps2 <= r.a_des_mps2 <= p.accel_max_mps2
    if abs(kappa) >= p.curvature_eps_1pm:
        assert r.v_ref_mps <= math.sqrt(p.friction_mu * p.g_mps2 / abs(kappa)) * (1 + 1e-12)
    assert r.v_ref_mps <= max(v + r.a_des_mps2 * p.sample_time_s, 0.0) + 1e-9
    assert speed_reference(fx, v, kappa, p) == r.v_ref_mps


def test_speed_reference_values():
    p = SpeedRefParams(virtual_mass=2.0, criterion_force=8.0, speed_limit_mps=33.0)
    assert speed_reference(8.0, 30.0, 0.0, p) == pytest.approx(30.0)  # F = F_C: hold speed
    assert speed_command(9.0, 30.0, 0.0, p).a_des_mps2 == pytest.approx(0.5)
    assert speed_reference(1e6, 32.9, 0.0, p) == pytest.approx(33.0)  # speed limit
    assert speed_reference(-1e6, 0.1, 0.0, p) == 0.0  # never negative
    kappa = 0.01  # curve cap sqrt(0.8*9.81/0.01) = 28.01 m/s
    r = speed_command(8.0, 30.0, -kappa, p)
    assert r.v_max_mps == pytest.approx(math.sqrt(0.8 * 9.81 / kappa))
    assert r.v_ref_mps == pytest.approx(r.v_max_mps)
    assert speed_command(8.0, 30.0, 0.5 * p.curvature_eps_1pm, p).v_max_mps == 33.0
    arr = speed_reference(np.array([8.0, 9.0]), 30.0, 0.0, p)
    assert arr.shape == (2,)


@pytest.mark.parametrize(
    ("args", "name"),
    [
        ((math.nan, 10.0, 0.0), "fx"),
        ((1.0, math.inf, 0.0), "speed_mps"),
        ((1.0, -1.0, 0.0), "speed_mps"),
        ((1.0, 10.0, [0.0, math.nan]), "curvature_1pm"),
    ],
)
def test_speed_reference_rejects_bad_inputs(args, name):
    p = SpeedRefParams(virtual_mass=1.0, criterion_force=1.0)
    with pytest.raises(ValueError, match=name):
        speed_reference(*args, p)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("virtual_mass", 0.0),
        ("virtual_mass", math.nan),
        ("criterion_force", -1.0),
        ("brake_max_mps2", -8.0),
        ("accel_max_mps2", math.inf),
        ("friction_mu", 0.0),
        ("g_mps2", -9.81),
        ("speed_limit_mps", 0.0),
        ("curvature_eps_1pm", 0.0),
        ("sample_time_s", -0.1),
    ],
)
def test_speed_params_invalid(field, value):
    kwargs = {"virtual_mass": 1.0, "criterion_force": 1.0, field: value}
    with pytest.raises(ValueError, match=field):
        SpeedRefParams(**kwargs)


# --- gaps found by mutation testing (docs/testing.md) -----------------------------------------

_SP = SpeedRefParams(virtual_mass=2.0, criterion_force=8.0, speed_limit_mps=33.0)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: alpha_weights(math.nan, 1.0, 10.0, 1.0), "gap_x_m"),
        (lambda: alpha_weights(1.0, math.nan, 10.0, 1.0), "gap_y_m"),
        (lambda: alpha_weights(1.0, 1.0, math.inf, 1.0), "sigma_x_m"),
        (lambda: alpha_weights(1.0, 1.0, 10.0, math.nan), "sigma_y_m"),
        (lambda: alpha_weights(1.0, 1.0, 10.0, 1.0, sigma_min_m=0.0), "sigma_min_m"),
        (lambda: alpha2_smooth(math.nan, 1.0), "gap_y_m"),
        (lambda: alpha2_smooth(1.0, math.nan), "sigma_y_m"),
        (lambda: alpha2_smooth(1.0, 1.0, blend_width=0.0), "blend_width"),
        (lambda: Alpha2Filter(max_rate_per_s=0.0), "max_rate_per_s"),
        (lambda: Alpha2Filter().update(["a"], [math.nan], 0.1), "alpha2_raw"),
        (lambda: Alpha2Filter().update(["a"], [0.5], -0.1), "dt_s"),
        (lambda: Alpha2Filter().update(["a", "a"], [0.5, 0.5], 0.1), "ids"),
        (lambda: speed_command(math.nan, 1.0, 0.0, _SP), "fx"),
        (lambda: speed_command(1.0, -1.0, 0.0, _SP), "speed_mps"),
        (lambda: speed_command(1.0, 1.0, math.nan, _SP), "curvature_1pm"),
    ],
)
def test_error_message_starts_with_the_argument(call, name: str) -> None:
    with pytest.raises(ValueError, match=rf"^{name} must"):
        call()


def test_alpha2_smooth_defaults_and_hand_values() -> None:
    """blend_width = 0.1 and sigma_min_m = 0.1 by default; s = (1 + tanh((r - 1)/w))/2."""
    assert alpha2_smooth(1.0, 1.0) == pytest.approx(0.5)  # s = 1/2, inner 0, outer 1
    r = 1.05
    s = 0.5 * (1.0 + math.tanh(0.05 / 0.1))
    inner = 2 / math.pi * math.atan(1 - r)
    outer = 2 / math.pi * math.atan2(1.0, r - 1)
    assert alpha2_smooth(1.05, 1.0) == pytest.approx((1 - s) * inner + s * outer, rel=1e-12)
    # sigma 0.05 m is floored at 0.1 m: gap 0.1 m is then at the safe distance
    assert alpha2_smooth(0.1, 0.05) == pytest.approx(0.5)


def test_alpha2_smooth_clips_a_negative_blend_at_zero() -> None:
    """r = 100, w = 1000: s = (1 + tanh(0.099))/2 = 0.549 < (2/pi) atan(99) = 0.994, so the
    blend s - (2/pi) atan(r - 1) is negative; the result is 0."""
    assert alpha2_smooth(100.0, 1.0, blend_width=1000.0) == 0.0


def test_alpha2_smooth_broadcasts_either_argument() -> None:
    assert alpha2_smooth(1.0, np.array([1.0, 2.0])).shape == (2,)
    assert alpha2_smooth(np.array([1.0, 2.0, 3.0]), 1.0).shape == (3,)


def test_alpha2_filter_default_rate_and_scalar_input() -> None:
    f = Alpha2Filter()
    assert f.update(["a"], 0.0, 0.1).tolist() == [0.0]  # a scalar for one obstacle
    assert f.update(["a"], np.array([[1.0]]), 0.1) == pytest.approx([0.2])  # 2 /s * 0.1 s
    assert f.update(["a"], 1.0, 0.25) == pytest.approx([0.7])


def test_speed_command_clips_the_acceleration_and_broadcasts() -> None:
    assert speed_command(1e6, 10.0, 0.0, _SP).a_des_mps2 == _SP.accel_max_mps2
    assert speed_command(-1e6, 10.0, 0.0, _SP).a_des_mps2 == -_SP.brake_max_mps2
    r = speed_command(np.array([8.0, 9.0]), 30.0, 0.0, _SP)
    assert r.v_max_mps.shape == r.a_des_mps2.shape == r.v_ref_mps.shape == (2,)
    r = speed_command(8.0, np.array([10.0, 20.0]), np.array([0.0, -0.01]), _SP)
    np.testing.assert_allclose(r.v_max_mps, [33.0, math.sqrt(0.8 * 9.81 / 0.01)])
    np.testing.assert_allclose(r.v_ref_mps, [10.0, 20.0])


def test_curvature_at_the_threshold_counts_as_curved() -> None:
    """|kappa| below curvature_eps_1pm is straight; at it, the curve cap applies."""
    p = SpeedRefParams(virtual_mass=2.0, criterion_force=8.0, curvature_eps_1pm=0.01)
    assert speed_command(8.0, 30.0, 0.01, p).v_max_mps == pytest.approx(
        math.sqrt(0.8 * 9.81 / 0.01)
    )
    assert speed_command(8.0, 30.0, math.nextafter(0.01, 0.0), p).v_max_mps == p.speed_limit_mps


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


@given(
    p=speed_params(),
    fx=st.one_of(st.floats(-1e6, 1e6), st.sampled_from([0.0, -0.0, 8.0])),
    v=st.one_of(st.floats(0.0, 80.0), st.sampled_from([0.0, -0.0])),
    kappa=st.one_of(st.floats(-1.0, 1.0), st.sampled_from([0.0, -0.0, 1e-4, -1e-4])),
)
def test_speed_command_of_floats_is_the_array_path_bit_for_bit(p, fx, v, kappa):
    """Floats take a path of Python float maths (one call per planner step): the same
    results as the numpy path, bit for bit (the sign of a zero included)."""
    scalar = speed_command(fx, v, kappa, p)
    array = speed_command(np.array([fx]), np.array([v]), np.array([kappa]), p)
    for got, want in zip(scalar, array, strict=True):
        assert type(got) is float
        assert _bits(got) == _bits(float(want[0])), (got, want)


@pytest.mark.parametrize("fx", [-1e6, 1e6, 0.0, -0.0])
@pytest.mark.parametrize("v", [0.0, -0.0, 33.0])
def test_speed_command_of_floats_at_the_bounds_is_the_array_path(fx, v):
    """At the clip's bounds, the speed limit and zero speed (equal values, signed zeros)."""
    p = SpeedRefParams(virtual_mass=1.0, criterion_force=0.0, speed_limit_mps=33.0)
    for kappa in (0.0, p.curvature_eps_1pm, p.friction_mu * p.g_mps2 / 33.0**2):
        scalar = speed_command(fx, v, kappa, p)
        array = speed_command(np.array([fx]), np.array([v]), np.array([kappa]), p)
        assert [_bits(x) for x in scalar] == [_bits(float(a[0])) for a in array]


def _alpha2_filter_in_numpy(state: dict, ids: list, raw: np.ndarray, step: float) -> np.ndarray:
    """The rate limiter as array code (the filter's form before it looped over floats)."""
    prev = np.array([state.get(i, np.nan) for i in ids], dtype=float)
    new = np.isnan(prev)
    delta = np.where(new, 0.0, raw - prev)
    limited = np.where(np.abs(delta) <= step, raw, prev + np.copysign(step, delta))
    return np.where(new, raw, limited)


def test_alpha2_filter_is_its_array_form_bit_for_bit():
    """Obstacles coming and going, steps of 0 s, raw values that jump, cross and repeat."""
    rng = np.random.default_rng(5)
    f = Alpha2Filter(max_rate_per_s=2.0)
    state: dict = {}
    pool = [f"v{i}" for i in range(12)]
    for _ in range(3000):
        ids = list(rng.choice(pool, size=int(rng.integers(0, 6)), replace=False))
        raw = rng.choice([0.0, 1.0, -0.0, 0.5]) + rng.random(len(ids)) * rng.choice(
            [0.0, 1e-9, 1.0]
        )
        dt = float(rng.choice([0.0, 0.05, 0.1, 0.3]))
        want = _alpha2_filter_in_numpy(state, ids, raw, 2.0 * dt)
        got = f.update(ids, raw, dt)
        assert got.dtype == want.dtype and got.shape == want.shape
        np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))
        state = dict(zip(ids, want.tolist(), strict=True))
