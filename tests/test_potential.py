"""Potential field (Eqs. 1-6): analytic gradients against central differences, shape, states."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from oapp_sumo.core import potential as pf
from oapp_sumo.core.potential import FieldParams, FieldState, Obstacles, RoadGeometry

ROAD = RoadGeometry()
W = 1.8
H = 1e-5


def _rel_err(analytic: np.ndarray, numeric: np.ndarray) -> float:
    scale = np.maximum(np.maximum(np.abs(analytic), np.abs(numeric)), 1e-3)
    return float(np.max(np.abs(analytic - numeric) / scale))


def _random_obstacles(rng: np.random.Generator, n: int) -> Obstacles:
    return Obstacles(
        x_m=rng.uniform(-60, 60, n),
        y_m=rng.uniform(-1.0, 8.0, n),
        a_x_m=rng.uniform(5, 130, n),
        a_y_m=rng.uniform(2, 9, n),
        weight_x=np.ones(n),
        weight_y=np.ones(n),
    )


@pytest.mark.parametrize("cutoff", [None, 1.0])
def test_road_edge_gradient_matches_finite_differences(cutoff: float | None) -> None:
    params = FieldParams(edge_cutoff_m=cutoff)
    rng = np.random.default_rng(1)
    y = rng.uniform(ROAD.y_lower_m - 1.0, ROAD.y_upper_m + 1.0, 2000)
    # Stay away from the kinks of the C1 construction, where the second derivative jumps.
    lo = y - ROAD.y_lower_m - W / 2
    up = ROAD.y_upper_m - y - W / 2
    kinks = [params.edge_min_clearance_m] + ([cutoff] if cutoff else [])
    ok = np.ones_like(y, bool)
    for k in kinks:
        ok &= (np.abs(lo - k) > 1e-3) & (np.abs(up - k) > 1e-3)
    y = y[ok]
    g = pf.road_edge_gradient(y, ROAD, W, params)
    num = (
        pf.road_edge_potential(y + H, ROAD, W, params)
        - pf.road_edge_potential(y - H, ROAD, W, params)
    ) / (2 * H)
    assert _rel_err(g, num) < 1e-6


def test_lane_divider_gradient_matches_finite_differences() -> None:
    params = FieldParams()
    y = np.random.default_rng(2).uniform(-3, 10, 2000)
    g = pf.lane_divider_gradient(y, ROAD, params)
    num = (
        pf.lane_divider_potential(y + H, ROAD, params)
        - pf.lane_divider_potential(y - H, ROAD, params)
    ) / (2 * H)
    assert _rel_err(g, num) < 1e-6


def test_attractive_gradient_is_constant_pull() -> None:
    params = FieldParams()
    gx, gy = pf.attractive_gradient(np.array([0.0, 100.0]), params)
    assert np.allclose(gx, -params.attraction_gain * params.preview_distance_m)
    assert np.allclose(gy, 0.0)
    x = np.linspace(-50, 50, 11)
    num = (
        pf.fixed_goal_potential(x + H, 80.0, params) - pf.fixed_goal_potential(x - H, 80.0, params)
    ) / (2 * H)
    assert _rel_err(params.attraction_gain * (x - 80.0), num) < 1e-6


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 20))
def test_obstacle_gradient_matches_finite_differences(seed: int, n: int) -> None:
    params = FieldParams()
    rng = np.random.default_rng(seed)
    ob = _random_obstacles(rng, n)
    x = rng.uniform(-80, 80, 50)
    y = rng.uniform(-1, 8, 50)
    gx, gy = pf.obstacle_gradient(x, y, ob.x_m, ob.y_m, ob.a_x_m, ob.a_y_m, params)

    def u(xx: np.ndarray, yy: np.ndarray) -> np.ndarray:
        return pf.obstacle_potential(xx, yy, ob.x_m, ob.y_m, ob.a_x_m, ob.a_y_m, params)

    nx = (u(x + H, y) - u(x - H, y)) / (2 * H)
    ny = (u(x, y + H) - u(x, y - H)) / (2 * H)
    # The potential has a kink on the RSS boundary (e = eps); skip points within a hair of it.
    q = ((x[:, None] - ob.x_m) / ob.a_x_m) ** 2 + ((y[:, None] - ob.y_m) / ob.a_y_m) ** 2
    ok = np.abs(q - 1.0) > 1e-4
    assert _rel_err(gx[ok], nx[ok]) < 1e-6
    assert _rel_err(gy[ok], ny[ok]) < 1e-6


def test_obstacle_potential_values() -> None:
    params = FieldParams(obstacle_amplitude=2.0, epsilon=0.1)
    u = pf.obstacle_potential(
        np.array([0.0, 10.0, 20.0, 0.0]),
        np.array([0.0, 0.0, 0.0, 3.0]),
        np.array([0.0]),
        np.array([0.0]),
        np.array([10.0]),
        np.array([3.0]),
        params,
    )[:, 0]
    assert u[0] == pytest.approx(2.0)  # A_OB at the centre
    assert u[1] == pytest.approx(0.0, abs=1e-12)  # zero on the boundary
    assert u[2] == 0.0  # zero outside, never attractive
    assert u[3] == pytest.approx(0.0, abs=1e-12)
    assert np.all(u >= 0)


def test_universal_potential_is_vectorised_and_sums_terms() -> None:
    params = FieldParams()
    ob = _random_obstacles(np.random.default_rng(3), 7)
    X, Y = np.meshgrid(np.linspace(-80, 80, 40), np.linspace(-1, 8, 30))
    U = pf.universal_potential(X, Y, ROAD, W, ob, params)
    assert U.shape == X.shape
    manual = (
        pf.road_edge_potential(Y, ROAD, W, params)
        + pf.lane_divider_potential(Y, ROAD, params)
        + pf.obstacle_potential(X, Y, ob.x_m, ob.y_m, ob.a_x_m, ob.a_y_m, params).sum(-1)
    )
    assert np.allclose(U, manual)


def test_net_force_is_minus_gradient_of_universal_field() -> None:
    params = FieldParams()
    ob = _random_obstacles(np.random.default_rng(4), 5)
    for x, y in [(0.0, 0.3), (-20.0, 3.0), (10.0, 6.5)]:
        f = pf.net_force(x, y, ROAD, W, ob, params)

        def u(xx: float, yy: float) -> float:
            return float(pf.universal_potential(xx, yy, ROAD, W, ob, params))

        fx_num = params.attractive_force - (u(x + H, y) - u(x - H, y)) / (2 * H)
        fy_num = -(u(x, y + H) - u(x, y - H)) / (2 * H)
        assert f.fx == pytest.approx(fx_num, rel=1e-6, abs=1e-8)
        assert f.fy == pytest.approx(fy_num, rel=1e-6, abs=1e-8)


def test_weights_scale_obstacle_components() -> None:
    params = FieldParams()
    base = Obstacles(
        np.array([30.0]),
        np.array([1.0]),
        np.array([60.0]),
        np.array([4.0]),
        np.array([1.0]),
        np.array([1.0]),
    )
    weighted = Obstacles(
        base.x_m, base.y_m, base.a_x_m, base.a_y_m, np.array([1.3]), np.array([0.4])
    )
    f1 = pf.net_force(0.0, 0.0, ROAD, W, base, params)
    f2 = pf.net_force(0.0, 0.0, ROAD, W, weighted, params)
    assert f2.obstacle_x[0] == pytest.approx(1.3 * f1.obstacle_x[0])
    assert f2.obstacle_y[0] == pytest.approx(0.4 * f1.obstacle_y[0])


def test_heading_uses_atan2_floor_and_clip() -> None:
    params = FieldParams(heading_max_rad=math.radians(20))
    assert pf.desired_heading(1.0, 1.0, params) == pytest.approx(math.radians(20))
    assert pf.desired_heading(8.7, 1.0, params) == pytest.approx(math.atan2(1.0, 8.7))
    assert pf.desired_heading(-5.0, 0.0, params) == 0.0  # backwards force: no flip to pi
    assert pf.desired_heading(-5.0, -1.0, params) == pytest.approx(-math.radians(20))


def test_collapsed_force_is_reported_as_local_minimum() -> None:
    params = FieldParams()
    # An obstacle dead ahead, close: its repulsion cancels the attraction.
    ob = Obstacles(
        np.array([6.0]),
        np.array([0.0]),
        np.array([40.0]),
        np.array([3.0]),
        np.array([1.0]),
        np.array([1.0]),
    )
    strong = FieldParams(obstacle_amplitude=400.0)
    f = pf.net_force(0.0, 0.0, ROAD, W, ob, strong)
    assert f.state is FieldState.LOCAL_MINIMUM
    assert math.isfinite(f.heading_rad)
    free = pf.net_force(0.0, 0.0, ROAD, W, Obstacles.empty(), params)
    assert free.state is FieldState.OK
    assert free.fx == pytest.approx(params.attractive_force)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("epsilon", 0.0),
        ("epsilon", 1.0),
        ("epsilon", float("nan")),
        ("attraction_gain", -1.0),
        ("obstacle_amplitude", float("inf")),
        ("divider_width_m", 0.0),
        ("edge_min_clearance_m", -0.1),
    ],
)
def test_invalid_field_params_name_the_field(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        FieldParams(**{field: value})


def test_road_geometry() -> None:
    assert ROAD.lane_count == 3
    assert np.allclose(ROAD.lane_centers_y_m, [0.0, 3.5, 7.0])
    assert np.allclose(ROAD.divider_y_m, [1.75, 5.25])
    assert ROAD.lane_index(3.0) == 1
    assert ROAD.lane_index(-5.0) == 0
    with pytest.raises(ValueError, match="lane_width_m"):
        RoadGeometry(lane_width_m=0.0)


# --- gaps found by mutation testing (docs/testing.md) -----------------------------------------


@pytest.mark.parametrize(
    ("field", "value", "allowed"),
    [
        ("edge_gain", -1.0, "finite and >= 0"),
        ("divider_amplitude", -0.1, "finite and >= 0"),
        ("route_force", -1.0, "finite and >= 0"),
        ("epsilon", 1.0, r"in \(0, 1\)"),
        ("local_minimum_ratio", 1.0, r"in \[0, 1\)"),
        ("local_minimum_ratio", -0.1, r"in \[0, 1\)"),
        ("attraction_gain", 0.0, "finite and > 0"),
    ],
)
def test_field_params_error_starts_with_the_field(field: str, value: float, allowed: str) -> None:
    with pytest.raises(ValueError, match=rf"^FieldParams\.{field} must be {allowed}, got"):
        FieldParams(**{field: value})


def test_field_params_zero_is_allowed_where_documented() -> None:
    """edge_gain, divider_amplitude, route_force >= 0 and local_minimum_ratio in [0, 1)."""
    p = FieldParams(edge_gain=0.0, divider_amplitude=0.0, route_force=0.0, local_minimum_ratio=0.0)
    assert (p.edge_gain, p.divider_amplitude, p.local_minimum_ratio) == (0.0, 0.0, 0.0)


def test_edge_cutoff_must_exceed_the_minimum_clearance() -> None:
    msg = r"^FieldParams\.edge_cutoff_m must exceed edge_min_clearance_m \(0\.05\), got 0\.05$"
    with pytest.raises(ValueError, match=msg):
        FieldParams(edge_cutoff_m=0.05)
    assert FieldParams(edge_cutoff_m=None).edge_cutoff_m is None


def test_road_geometry_validation_messages() -> None:
    with pytest.raises(ValueError, match=r"^RoadGeometry\.y_upper_m must be at least one lane"):
        RoadGeometry(y_lower_m=0.0, y_upper_m=3.0, lane_width_m=3.5)
    with pytest.raises(ValueError, match=r"^RoadGeometry\.route_pull must be in \[0, 1\]"):
        RoadGeometry(route_pull=1.5)
    with pytest.raises(ValueError, match=r"^RoadGeometry\.target_y_m must be finite, got nan"):
        RoadGeometry(target_y_m=math.nan)
    increasing = r"^RoadGeometry\.boundaries_y_m must be at least two increasing finite values"
    for b in [
        (-1.75,),
        (-1.75, math.nan, 8.75),
        (-1.75, 1.75, 1.75, 8.75),
        (-1.75, 5.0, 2.0, 8.75),
    ]:
        with pytest.raises(ValueError, match=increasing):
            RoadGeometry(boundaries_y_m=b)
    ends = r"^RoadGeometry\.boundaries_y_m must start at y_lower_m and end at y_upper_m"
    for b in [(-1.75, 1.75, 8.0), (-1.0, 1.75, 8.75)]:
        with pytest.raises(ValueError, match=ends):
            RoadGeometry(boundaries_y_m=b)


def test_road_geometry_accepts_its_limits() -> None:
    """One lane exactly as wide as the road, a road at negative Y, two boundaries."""
    one = RoadGeometry(y_lower_m=0.0, y_upper_m=3.5, lane_width_m=3.5)
    assert one.lane_count == 1
    right = RoadGeometry(y_lower_m=-10.5, y_upper_m=0.0, lane_width_m=3.5)
    assert np.allclose(right.lane_centers_y_m, [-8.75, -5.25, -1.75])
    two = RoadGeometry(y_lower_m=-2.0, y_upper_m=2.0, lane_width_m=4.0, boundaries_y_m=(-2.0, 2.0))
    assert two.lane_count == 1


def test_lane_index_on_boundaries_and_beyond_the_top_lane() -> None:
    """Lane i covers [b_i, b_(i+1)); Y beyond the road is clipped to the outer lanes."""
    assert [ROAD.lane_index(y) for y in (-1.75, 1.75, 5.25, 8.75, 100.0)] == [0, 1, 2, 2, 2]


def test_lane_indices_is_lane_index_of_every_y() -> None:
    """The array form: the same lanes, below the road (-20 m: lane 0) and above it included."""
    ys = np.array([-20.0, -1.75, 0.0, 1.75, 5.25, 8.75, 100.0])
    assert ROAD.lane_indices(ys).tolist() == [0, 0, 0, 1, 2, 2, 2]
    assert ROAD.lane_indices(ys).tolist() == [ROAD.lane_index(y) for y in ys]


def test_open_boundary_out_of_range_is_ignored() -> None:
    road = RoadGeometry(open_boundaries=(2, 5))  # only 2 interior dividers: 0 and 1
    assert np.allclose(road.marking_y_m(False), [1.75, 5.25])
    assert np.allclose(RoadGeometry(open_boundaries=(1,)).marking_y_m(True), [-1.75, 1.75, 8.75])


def test_road_corridor_validation_and_lookup() -> None:
    a, b = RoadGeometry(), RoadGeometry(lane_width_m=3.0, y_lower_m=-1.5, y_upper_m=7.5)
    with pytest.raises(ValueError, match=r"^RoadCorridor needs one x_m per section"):
        pf.RoadCorridor((0.0, 10.0), (a,))
    with pytest.raises(ValueError, match=r"^RoadCorridor needs one x_m per section"):
        pf.RoadCorridor((), ())
    with pytest.raises(ValueError, match=r"^RoadCorridor\.x_m must be finite and increase, got"):
        pf.RoadCorridor((0.0, 0.0), (a, b))
    with pytest.raises(ValueError, match=r"^RoadCorridor\.x_m must be finite and increase, got"):
        pf.RoadCorridor((0.0, math.nan), (a, b))
    c = pf.RoadCorridor((0.0, 10.0), (a, b))
    assert c.at(-5.0) is a and c.at(9.99) is a and c.at(10.0) is b and c.at(50.0) is b


def test_attractive_terms_hand_values() -> None:
    p = FieldParams(attraction_gain=0.5, preview_distance_m=4.0)
    u = pf.attractive_potential(np.array([0.0, 7.0, -3.0]), p)
    assert u.shape == (3,) and np.all(u == 4.0)  # 0.5 * 0.5 * 4^2
    gx, gy = pf.attractive_gradient(np.array([1.0, 2.0]), p)
    assert gx.shape == gy.shape == (2,)
    assert np.all(gx == -2.0) and np.all(gy == 0.0)


def test_road_edge_hand_values() -> None:
    """Eq. 2 at clearances of 0.4 m (inside d_0 = 0.8) and 0 m (the linear extension below
    d_min = 0.05): U = xi/2 (1/d - 1/d_0)^2, dU/dd = -xi (1/d - 1/d_0)/d^2, for W = 1.8 m."""
    p = FieldParams()  # xi = 0.05, d_min = 0.05, d_0 = 0.8
    xi, w = 0.05, 1.8
    y_low, y_up = -1.75 + 0.5 * w + 0.4, 8.75 - 0.5 * w - 0.4  # 0.4 m from each edge
    core = 1 / 0.4 - 1 / 0.8
    u = pf.road_edge_potential(np.array([y_low, y_up]), ROAD, w, p)
    g = pf.road_edge_gradient(np.array([y_low, y_up]), ROAD, w, p)
    np.testing.assert_allclose(u, [0.5 * xi * core**2] * 2, rtol=1e-12)
    du = -xi * core / 0.4**2  # -0.390625
    np.testing.assert_allclose(g, [du, -du], rtol=1e-12)  # pushes away from each edge
    # without the cut-off: U = xi/2 (1/d)^2 from the near edge, plus the far edge's term
    far = 10.5 - w - 0.4
    u_none = pf.road_edge_potential(y_low, ROAD, w, FieldParams(edge_cutoff_m=None))
    assert u_none == pytest.approx(0.5 * xi * (1 / 0.4**2 + 1 / far**2), rel=1e-12)
    # at zero clearance, below d_min: the tangent at d_min continued linearly
    core_min = 1 / 0.05 - 1 / 0.8
    u_min, du_min = 0.5 * xi * core_min**2, -xi * core_min / 0.05**2
    y0 = -1.75 + 0.5 * w
    assert pf.road_edge_potential(y0, ROAD, w, p) == pytest.approx(u_min + du_min * -0.05)
    assert pf.road_edge_gradient(y0, ROAD, w, p) == pytest.approx(du_min)
    # in the middle lane both clearances exceed d_0: no edge term at all
    assert pf.road_edge_potential(3.5, ROAD, w, p) == 0.0


def test_divider_hand_values() -> None:
    """Eq. 3: A exp(-(Y - Y_i)^2 / (2 s^2)) summed over the two dividers (no edge ridges)."""
    s, a = 0.8, 0.6
    p = FieldParams(divider_amplitude=a, divider_width_m=s, edge_markings=False)
    y = 1.75 + s  # one width above the lower divider, 3.5 - s below the upper one
    far = 3.5 - s
    g_near, g_far = a * math.exp(-0.5), a * math.exp(-(far**2) / (2 * s**2))
    assert pf.lane_divider_potential(y, ROAD, p) == pytest.approx(g_near + g_far, rel=1e-12)
    slope = -(s * g_near - far * g_far) / s**2  # dU/dY = -sum (Y - Y_i)/s^2 * g_i
    assert pf.lane_divider_gradient(y, ROAD, p) == pytest.approx(slope, rel=1e-12)


def test_road_terms_accept_empty_input() -> None:
    p = FieldParams()
    for f in (pf.road_edge_potential, pf.road_edge_gradient):
        out = f(np.zeros(0), ROAD, W, p)
        assert out.shape == (0,) and out.dtype == float
    for f in (pf.lane_divider_potential, pf.lane_divider_gradient):
        out = f(np.zeros(0), ROAD, p)
        assert out.shape == (0,) and out.dtype == float


def test_ellipse_semi_axes_hand_values() -> None:
    """a = max(sigma, sigma_min) + (ego + obstacle)/2, lengths along X, widths along Y."""
    p = FieldParams(sigma_min_m=0.1)
    a_x, a_y = pf.ellipse_semi_axes(np.array([10.0, 0.0]), np.array([0.05, 2.0]), 4.5, 1.8,
                                    np.array([5.5, 4.0]), np.array([2.2, 1.8]), p)  # fmt: skip
    np.testing.assert_allclose(a_x, [15.0, 0.1 + 4.25])
    np.testing.assert_allclose(a_y, [0.1 + 2.0, 3.8])


def test_empty_obstacles_have_six_empty_arrays() -> None:
    ob = Obstacles.empty()
    assert len(ob) == 0
    for name in ("x_m", "y_m", "a_x_m", "a_y_m", "weight_x", "weight_y"):
        assert getattr(ob, name).shape == (0,), name


def test_universal_potential_fixed_goal_and_shapes() -> None:
    p = FieldParams()
    x = np.array([-10.0, 0.0, 25.0])
    base = pf.universal_potential(x, 0.3, ROAD, W, Obstacles.empty(), p)
    assert base.shape == (3,)  # the shape of x, though the road terms depend on y only
    assert np.all(base == base[0])
    goal = pf.universal_potential(x, 0.3, ROAD, W, Obstacles.empty(), p, x_goal_m=20.0)
    np.testing.assert_allclose(goal - base, 0.5 * 0.29 * (x - 20.0) ** 2)
    assert pf.universal_potential(
        0.0, np.array([0.0, 3.5]), ROAD, W, Obstacles.empty(), p
    ).shape == (2,)


def test_route_force_hand_values() -> None:
    """route_pull * route_force * tanh((Y_target - Y) / route_width_m), off when any is off."""
    p = FieldParams(route_force=2.0, route_width_m=2.0)
    road = RoadGeometry(target_y_m=3.5, route_pull=1.0)
    assert pf.route_force(0.5, road, p) == pytest.approx(2.0 * math.tanh(1.5), rel=1e-12)
    half = RoadGeometry(target_y_m=3.5, route_pull=0.25)
    assert pf.route_force(7.5, half, p) == pytest.approx(0.5 * math.tanh(-2.0), rel=1e-12)
    assert pf.route_force(0.5, RoadGeometry(route_pull=0.5), p) == 0.0  # no target
    assert pf.route_force(0.5, RoadGeometry(target_y_m=3.5), p) == 0.0  # no pull


def test_net_force_sums_the_route_pull_with_obstacles() -> None:
    p = FieldParams(route_force=1.5, route_width_m=1.0)
    road = RoadGeometry(target_y_m=3.5, route_pull=0.5, open_boundaries=(0,))
    ob = Obstacles(np.array([20.0]), np.array([0.5]), np.array([40.0]), np.array([3.0]),
                   np.array([1.0]), np.array([1.0]))  # fmt: skip
    f = pf.net_force(0.0, 0.2, road, W, ob, p)
    assert f.route_y == pytest.approx(0.75 * math.tanh(3.3)) and f.route_y > 0.5
    assert f.fy == pytest.approx(f.edge_y + f.divider_y + f.route_y + f.obstacle_y.sum())
    assert f.attractive_x == p.attractive_force
    assert f.fx == pytest.approx(p.attractive_force + f.obstacle_x.sum())


def test_field_state_threshold() -> None:
    """LOCAL_MINIMUM strictly below local_minimum_ratio * F_AT (0.1 * 8.7 = 0.87 here)."""
    p = FieldParams()
    limit = p.local_minimum_ratio * p.attractive_force
    assert pf.field_state(limit, p) is FieldState.OK
    assert pf.field_state(math.nextafter(limit, 0.0), p) is FieldState.LOCAL_MINIMUM
    assert pf.field_state(0.5, p) is FieldState.LOCAL_MINIMUM
