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
