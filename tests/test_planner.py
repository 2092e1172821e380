"""The planner interface and PF-CS / PF-SP / PF-OAPP behaviour on hand-made snapshots."""

from __future__ import annotations

import math

import numpy as np
import pytest

from oapp_sumo.core import potential
from oapp_sumo.core.perception import Label
from oapp_sumo.core.potential import RoadGeometry
from oapp_sumo.planning import planner as pl

ROAD = RoadGeometry()


def _obstacles(x: float, y: float, vx: float, vy: float, label: Label) -> pl.PerceivedObstacles:
    return pl.PerceivedObstacles(
        ids=("hidden",),
        x_m=np.array([x]),
        y_m=np.array([y]),
        vx_mps=np.array([vx]),
        vy_mps=np.array([vy]),
        length_m=np.array([4.5]),
        width_m=np.array([1.8]),
        labels=np.array([label], np.int8),
    )


def _input(obstacles: pl.PerceivedObstacles, t: float = 0.0) -> pl.PlannerInput:
    ego = pl.EgoState(x_m=0.0, y_m=0.0, yaw_rad=0.0, speed_mps=30.0)
    return pl.PlannerInput(time_s=t, ego=ego, obstacles=obstacles, road=ROAD)


@pytest.mark.parametrize("make", [pl.pf_cs, pl.pf_sp, pl.pf_oapp])
def test_free_road_goes_straight_at_constant_speed(make) -> None:
    out = make().plan(_input(pl.PerceivedObstacles.empty()))
    assert out.speed_ref_mps == pytest.approx(30.0)
    assert np.allclose(out.path.y_m, 0.0, atol=1e-9)
    assert np.all(np.diff(out.path.x_m) > 0)
    assert out.path.x_m[-1] == pytest.approx(30.0 * 2.0)
    assert out.diagnostics.fx == pytest.approx(8.7)
    assert out.diagnostics.fy == pytest.approx(0.0, abs=1e-9)
    assert not out.diagnostics.local_minimum
    assert (out.diagnostics.alpha1, out.diagnostics.alpha2) == (1.0, 1.0)


def test_speed_planning_brakes_for_an_obstacle_inside_the_rss_zone() -> None:
    ob = _obstacles(60.0, 2.0, 27.0, -2.5, Label.VISIBLE)
    cs = pl.pf_cs().plan(_input(ob))
    sp = pl.pf_sp().plan(_input(ob))
    assert cs.speed_ref_mps == pytest.approx(30.0)
    assert sp.speed_ref_mps < 30.0
    assert sp.diagnostics.fx < 8.7
    # Obstacle on the left: the field pushes the ego to the right.
    assert sp.diagnostics.force_obstacles_y < 0
    assert bool(sp.diagnostics.rss.violation[0])


def test_oapp_reweights_only_emerged_obstacles() -> None:
    visible = _obstacles(60.0, 2.0, 27.0, -2.5, Label.VISIBLE)
    emerged = _obstacles(60.0, 2.0, 27.0, -2.5, Label.EMERGED)
    sp = pl.pf_sp().plan(_input(emerged))
    oapp_visible = pl.pf_oapp().plan(_input(visible))
    oapp_emerged = pl.pf_oapp().plan(_input(emerged))
    assert oapp_visible.diagnostics.fx == pytest.approx(sp.diagnostics.fx)
    d = oapp_emerged.diagnostics
    assert d.alpha1 > 1.0
    assert d.alpha2 < 1.0
    assert d.force_obstacles_x == pytest.approx(d.alpha1 * sp.diagnostics.force_obstacles_x)
    assert d.force_obstacles_y == pytest.approx(d.alpha2 * sp.diagnostics.force_obstacles_y)
    assert oapp_emerged.speed_ref_mps < sp.speed_ref_mps
    assert abs(d.fy) < abs(sp.diagnostics.fy)


def test_local_path_predicts_obstacles_at_constant_velocity() -> None:
    # A car crossing to the right ahead: each waypoint's heading is the field's heading there,
    # with the obstacle moved to where constant velocity puts it at that waypoint's time.
    planner = pl.pf_cs()
    ob = _obstacles(40.0, 3.5, 27.0, -3.0, Label.VISIBLE)
    out = planner.plan(_input(ob))
    path = out.path
    cfg = planner.config
    d = out.diagnostics
    a_x, a_y = potential.ellipse_semi_axes(
        d.rss.sigma_x_m, d.rss.sigma_y_m, 4.5, 1.8, ob.length_m, ob.width_m, cfg.field
    )
    for k in (3, 10, 20):
        moved = potential.Obstacles(
            ob.x_m + ob.vx_mps * path.t_s[k],
            ob.y_m + ob.vy_mps * path.t_s[k],
            np.asarray(a_x),
            np.asarray(a_y),
            np.ones(1),
            np.ones(1),
        )
        f = potential.net_force(path.x_m[k], path.y_m[k], ROAD, 1.8, moved, cfg.field)
        assert path.yaw_rad[k] == pytest.approx(f.heading_rad, abs=1e-12)
        step = np.hypot(path.x_m[k] - path.x_m[k - 1], path.y_m[k] - path.y_m[k - 1])
        assert step == pytest.approx(30.0 * cfg.path_dt_s)
    assert np.all(np.isfinite(path.y_m))


def test_user_planner_through_the_interface() -> None:
    class Stop(pl.Planner):
        name = "stop"

        def plan(self, inp: pl.PlannerInput) -> pl.PlannerOutput:
            t = np.array([0.0, 1.0])
            path = pl.LocalPath(t, inp.ego.x_m + t, np.full(2, inp.ego.y_m), np.zeros(2))
            return pl.PlannerOutput(path, 0.0, pl.PlannerDiagnostics(0, 0, 1, 1, False))

    p: pl.Planner = Stop()
    p.reset()
    assert p.plan(_input(pl.PerceivedObstacles.empty())).speed_ref_mps == 0.0
    with pytest.raises(TypeError):
        pl.Planner()  # type: ignore[abstract]


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"speed_mode": "fast"}, "speed_mode"),
        ({"horizon_s": 0.0}, "horizon_s"),
        ({"path_dt_s": math.nan}, "path_dt_s"),
        ({"cruise_speed_mps": -1.0}, "cruise_speed_mps"),
    ],
)
def test_invalid_planner_config(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        pl.PFPlannerConfig(**kwargs)


def test_criterion_force_must_match_attraction() -> None:
    from oapp_sumo.core.oapp import SpeedRefParams

    with pytest.raises(ValueError, match="criterion_force"):
        pl.PFPlannerConfig(speed=SpeedRefParams(virtual_mass=1.0, criterion_force=5.0))


def _heading_steps(path: pl.LocalPath) -> tuple[np.ndarray, np.ndarray]:
    step = np.hypot(np.diff(path.x_m), np.diff(path.y_m))
    heading = np.arctan2(np.diff(path.y_m), np.diff(path.x_m))
    return step, heading


@pytest.mark.parametrize("a_lat", [1.0, 4.0])
def test_lateral_acceleration_limit_bounds_the_path_curvature(a_lat: float) -> None:
    ob = _obstacles(25.0, 1.0, 27.0, -2.5, Label.VISIBLE)  # close, cutting in: a sharp turn
    free = pl.pf_sp().plan(_input(ob))
    limited = pl.pf_sp(max_lateral_accel_mps2=a_lat).plan(_input(ob))
    step, heading = _heading_steps(limited.path)
    speed = limited.speed_ref_mps
    turn_max = a_lat / speed**2 * step[0]
    # starts along the ego's heading (0) and never turns faster than a / v^2
    assert abs(heading[0]) <= turn_max + 1e-9
    assert np.all(np.abs(np.diff(heading)) <= turn_max + 1e-9)
    # the paper's planner (no limit) turns at once, more sharply than that
    _, free_heading = _heading_steps(free.path)
    assert abs(free_heading[0]) > turn_max
    # the lateral acceleration of the limited path: v^2 * curvature <= a
    curvature = np.abs(np.diff(heading)) / step[1:]
    assert np.all(speed**2 * curvature <= a_lat * (1 + 1e-6))


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_lateral_acceleration_limit_must_be_positive(bad: float) -> None:
    with pytest.raises(ValueError, match="max_lateral_accel_mps2"):
        pl.PFPlannerConfig(max_lateral_accel_mps2=bad)


def test_rss_proper_response_brakes_for_a_close_leader() -> None:
    # A leader 10 m ahead in the ego's lane, 5 m/s slower: the paper's field barely brakes
    # (its longitudinal gradient vanishes near the obstacle); the proper response brakes with
    # at least brake_min.
    ob = _obstacles(10.0, 0.0, 25.0, 0.0, Label.VISIBLE)
    plain = pl.pf_oapp().plan(_input(ob))
    safe = pl.pf_oapp(rss_proper_response=True).plan(_input(ob))
    b_min = pl.PFPlannerConfig().rss.brake_min_mps2
    assert plain.diagnostics.accel_des_mps2 > -b_min
    assert safe.diagnostics.accel_des_mps2 <= -b_min
    assert safe.speed_ref_mps < plain.speed_ref_mps
    # no leader: no change
    free = pl.pf_oapp(rss_proper_response=True).plan(_input(pl.PerceivedObstacles.empty()))
    assert free.speed_ref_mps == pytest.approx(30.0)
    # an obstacle behind does not make the ego brake
    behind = _obstacles(-10.0, 0.0, 35.0, 0.0, Label.VISIBLE)
    back = pl.pf_oapp(rss_proper_response=True).plan(_input(behind))
    assert back.diagnostics.accel_des_mps2 > -b_min


def test_the_yaml_planner_section_mirrors_the_config() -> None:
    """``planner:`` of a parameter set has PFPlannerConfig's scalar fields and defaults."""
    import dataclasses

    from oapp_sumo.config.parameter_sets import PlannerSection

    section = dataclasses.asdict(PlannerSection())
    config = pl.PFPlannerConfig()
    nested = {"field", "rss", "speed"}
    assert set(section) == {f.name for f in dataclasses.fields(config)} - nested
    assert section == {name: getattr(config, name) for name in section}


def _reference_path(planner: pl.PFPlanner, inp: pl.PlannerInput) -> pl.LocalPath:
    """The local path by its definition: every obstacle in the field at every point."""
    cfg = planner.config
    out = planner.plan(inp)  # for the ellipses, weights and speed of this input
    ob, d = inp.obstacles, out.diagnostics
    if len(ob):
        a_x, a_y = potential.ellipse_semi_axes(
            d.rss.sigma_x_m, d.rss.sigma_y_m, 4.5, 1.8, ob.length_m, ob.width_m, cfg.field
        )
    n = round(cfg.horizon_s / cfg.path_dt_s) + 1
    t = np.arange(n) * cfg.path_dt_s
    step_m = max(out.speed_ref_mps, pl.MIN_PATH_SPEED_MPS) * cfg.path_dt_s
    f0 = math.atan2(out.path.y_m[1] - out.path.y_m[0], out.path.x_m[1] - out.path.x_m[0])
    x, y, heading = inp.ego.x_m, inp.ego.y_m, out.path.yaw_rad[0]
    turn = math.inf
    if cfg.max_lateral_accel_mps2 is not None:
        turn = cfg.max_lateral_accel_mps2 / max(out.speed_ref_mps, 5.0) ** 2 * step_m
    assert f0 == pytest.approx(heading, abs=1e-9)
    xs, ys, yaws = [x], [y], [heading]
    for k in range(1, n):
        x += step_m * math.cos(heading)
        y += step_m * math.sin(heading)
        if len(ob):
            moved = potential.Obstacles(
                ob.x_m + ob.vx_mps * t[k],
                ob.y_m + ob.vy_mps * t[k],
                np.asarray(a_x),
                np.asarray(a_y),
                np.ones(len(ob)),
                np.ones(len(ob)),
            )
        else:
            moved = potential.Obstacles.empty()
        target = potential.net_force(x, y, inp.road, 1.8, moved, cfg.field).heading_rad
        heading += max(-turn, min(turn, target - heading))
        xs.append(x)
        ys.append(y)
        yaws.append(heading)
    return pl.LocalPath(t, np.array(xs), np.array(ys), np.array(yaws))


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("n", [6, 40])
@pytest.mark.parametrize("a_lat", [None, 4.0])
def test_culled_path_is_the_full_field_path_bit_for_bit(
    seed: int, n: int, a_lat: float | None
) -> None:
    """The local path evaluates at each point only the obstacles whose RSS ellipse can reach
    it; that path is exactly the one of the whole field (light and dense traffic)."""
    rng = np.random.default_rng(seed)
    ob = pl.PerceivedObstacles(
        ids=tuple(f"v{i}" for i in range(n)),
        x_m=rng.uniform(-60.0, 150.0, n),
        y_m=rng.choice([-3.5, 0.0, 3.5, 7.0], n) + rng.normal(0.0, 0.4, n),
        vx_mps=rng.uniform(15.0, 35.0, n),
        vy_mps=rng.normal(0.0, 0.8, n),
        length_m=np.full(n, 4.5),
        width_m=np.full(n, 1.8),
        labels=np.full(n, Label.VISIBLE, np.int8),
    )
    road = RoadGeometry(y_lower_m=-5.25, y_upper_m=8.75)
    ego = pl.EgoState(x_m=0.0, y_m=rng.normal(0.0, 0.5), yaw_rad=rng.normal(0, 0.03), speed_mps=28)
    inp = pl.PlannerInput(time_s=0.0, ego=ego, obstacles=ob, road=road)
    planner = pl.pf_sp(max_lateral_accel_mps2=a_lat)
    got = planner.plan(inp).path
    want = _reference_path(pl.pf_sp(max_lateral_accel_mps2=a_lat), inp)
    for name in ("x_m", "y_m", "yaw_rad"):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name))


def _drivable(**overrides) -> pl.PFPlanner:
    """PF-OAPP with the drivable sets' path and floors (controllers/pf-oapp.yaml)."""
    return pl.pf_oapp(max_lateral_accel_mps2=4.0, rss_floor=True, **overrides)


def _beside_input(yaw_rad: float, merger_vy_mps: float, side: float = -1.0) -> pl.PlannerInput:
    """The ego 0.6 m left of its lane's centre; a car 3 m behind it in the lane to the right
    (``side`` -1) or left (+1), moving sideways at ``merger_vy_mps`` [m/s] (left +)."""
    ob = _obstacles(-3.0, 0.6 + side * 3.5, 25.0, merger_vy_mps, Label.VISIBLE)
    ego = pl.EgoState(x_m=0.0, y_m=0.6, yaw_rad=yaw_rad, speed_mps=25.0)
    return pl.PlannerInput(time_s=0.0, ego=ego, obstacles=ob, road=ROAD)


@pytest.mark.parametrize("yaw_rad", [-0.02, 0.0, 0.02])
def test_rss_lateral_response_never_heads_towards_a_car_merging_into_the_ego(
    yaw_rad: float,
) -> None:
    inp = _beside_input(yaw_rad, merger_vy_mps=1.5)
    on = _drivable(rss_lateral_response=True).plan(inp)
    assert bool(on.diagnostics.rss.violation[0])
    yaw = on.path.yaw_rad
    # heading towards the merger (right) only while braking the ego's own yaw, never more
    assert np.all(yaw >= min(yaw_rad, 0.0) - 1e-12)
    assert np.all(np.diff(yaw[yaw < 0.0]) >= 0.0)  # turning back to parallel
    assert yaw[-1] >= 0.0
    # and no further away than the ego heads now: the path the tracker gets is no S-curve
    assert np.all(yaw <= max(yaw_rad, 0.0) + 1e-12)
    off = _drivable().plan(inp)  # the field alone swerves away, further than the ego heads
    assert off.path.yaw_rad.max() > max(yaw_rad, 0.0) + 1e-3


def test_rss_lateral_response_mirrors_for_a_car_on_the_left() -> None:
    inp = _beside_input(0.02, merger_vy_mps=-1.5, side=1.0)
    yaw = _drivable(rss_lateral_response=True).plan(inp).path.yaw_rad
    assert np.all(yaw <= 0.02 + 1e-12)
    assert yaw[-1] <= 0.0


@pytest.mark.parametrize("merger_vy_mps", [0.0, 0.1, -1.5])  # holding, within the tolerance, away
def test_rss_lateral_response_ignores_a_car_not_moving_towards_the_ego(
    merger_vy_mps: float,
) -> None:
    inp = _beside_input(-0.02, merger_vy_mps)
    on = _drivable(rss_lateral_response=True).plan(inp)
    off = _drivable().plan(inp)
    np.testing.assert_array_equal(on.path.yaw_rad, off.path.yaw_rad)


def _traffic(n: int = 12) -> pl.PerceivedObstacles:
    rng = np.random.default_rng(3)
    return pl.PerceivedObstacles(
        ids=tuple(f"v{i}" for i in range(n)),
        x_m=rng.uniform(-40.0, 80.0, n),
        y_m=rng.choice([-3.5, 0.0, 3.5], n) + rng.normal(0.0, 0.3, n),
        vx_mps=rng.uniform(-1.0, 35.0, n),
        vy_mps=rng.normal(0.0, 0.5, n),
        length_m=np.full(n, 4.5),
        width_m=np.full(n, 1.8),
        labels=rng.choice([Label.VISIBLE, Label.EMERGED], n).astype(np.int8),
    )


def _ego_key(ego: pl.EgoState) -> tuple[float, ...]:
    return (ego.x_m, ego.road_vx_mps, ego.y_m, ego.road_vy_mps, ego.length_m, ego.width_m)


def _assert_same_output(a: pl.PlannerOutput, b: pl.PlannerOutput) -> None:
    assert a.speed_ref_mps == b.speed_ref_mps
    for name in ("x_m", "y_m", "yaw_rad"):
        np.testing.assert_array_equal(getattr(a.path, name), getattr(b.path, name))
    for x, y in zip(a.diagnostics.rss, b.diagnostics.rss, strict=True):
        np.testing.assert_array_equal(x, y)


def _carried_rss(ob: pl.PerceivedObstacles, ego: pl.EgoState, params) -> object:
    from oapp_sumo.core import rss

    return rss.rss_state(
        ego.x_m,
        ego.road_vx_mps,
        ego.y_m,
        ego.road_vy_mps,
        ob.x_m,
        np.maximum(ob.vx_mps, 0.0),
        ob.y_m,
        ob.vy_mps,
        ego_length_m=ego.length_m,
        ego_width_m=ego.width_m,
        ob_length_m=ob.length_m,
        ob_width_m=ob.width_m,
        params=params,
    )


@pytest.mark.parametrize("make", [pl.pf_sp, pl.pf_oapp])
def test_a_carried_rss_state_is_the_planners_own_bit_for_bit(make) -> None:
    """The runner hands the planner the ground truth's RSS state of the perceived obstacles
    (PerceivedObstacles.with_rss): the plan is the one the planner computes itself."""
    ob = _traffic()
    inp = _input(ob)
    params = make().config.rss
    carried = _input(ob.with_rss(_ego_key(inp.ego), params, _carried_rss(ob, inp.ego, params)))
    _assert_same_output(make().plan(carried), make().plan(inp))


def test_a_carried_rss_state_is_used_only_for_its_ego_and_parameters() -> None:
    """A state carried for another ego or other parameters is ignored (computed anew); one
    for this ego and equal parameters is used (a made-up state shows it); a copy made with
    dataclasses.replace carries none."""
    import dataclasses

    from oapp_sumo.core import rss

    ob = _traffic()
    inp = _input(ob)
    params = pl.pf_sp().config.rss
    own = _carried_rss(ob, inp.ego, params)
    fake = rss.RSSState(*own[:4], *(np.ones(len(ob), bool) for _ in range(3)))  # all violate
    plain = pl.pf_sp().plan(inp)
    key = _ego_key(inp.ego)
    other_key = (key[0] + 1.0, *key[1:])
    other_params = dataclasses.replace(params, response_time_s=params.response_time_s + 0.1)
    for held in (ob.with_rss(other_key, params, fake), ob.with_rss(key, other_params, fake)):
        assert held.rss_for(key, params) is None
        _assert_same_output(pl.pf_sp().plan(_input(held)), plain)
    used = ob.with_rss(key, dataclasses.replace(params), fake)  # equal, not the same object
    assert used.rss_for(key, params) is fake
    out = pl.pf_sp().plan(_input(used))
    assert bool(np.all(out.diagnostics.rss.violation))
    assert not bool(np.all(plain.diagnostics.rss.violation))
    assert dataclasses.replace(used).rss_for(key, params) is None
    assert used == ob  # the carried state takes no part in equality


def _reach_boxes_numpy(x0, y0, h0, n, step, turn, h_max):
    """The reach boxes as the array code before the float loop computed them (reference)."""
    k = np.arange(n)
    turned = k * turn if math.isfinite(turn) else np.where(k, math.inf, 0.0)
    lo = np.maximum(h0 - turned, min(h0, -h_max)) - potential._BOX_HEADING_RAD
    hi = np.minimum(h0 + turned, max(h0, h_max)) + potential._BOX_HEADING_RAD
    tame = (lo >= -0.5 * math.pi) & (hi <= 0.5 * math.pi)
    c_lo, c_hi, s_lo, s_hi = np.cos(lo), np.cos(hi), np.sin(lo), np.sin(hi)
    ranges = (
        np.where(tame, np.minimum(c_lo, c_hi), -1.0),
        np.where(tame & ((lo > 0.0) | (hi < 0.0)), np.maximum(c_lo, c_hi), 1.0),
        np.where(tame, s_lo, -1.0),
        np.where(tame, s_hi, 1.0),
    )
    start = (x0, x0, y0, y0)
    slack = potential._BOX_ABS_M + potential._BOX_REL * (abs(x0) + abs(y0) + n * step)
    signs = (-1.0, 1.0, -1.0, 1.0)
    return [
        s + step * np.concatenate(([0.0], np.cumsum(r[:-1]))) + sign * slack
        for s, r, sign in zip(start, ranges, signs, strict=True)
    ]


@pytest.mark.parametrize("seed", range(6))
def test_reach_boxes_hold_every_path_the_field_can_steer(seed) -> None:
    """Point k of a local path lies in box k whatever headings the field asks for (within
    +-heading_max, turned at most turn_max per point), and the boxes are the array
    reference's up to rounding (the slack of ~1e-9 m covers it)."""
    rng = np.random.default_rng(seed)
    h_max = pl.PFPlannerConfig().field.heading_max_rad
    for _ in range(40):
        x0, y0 = rng.uniform(-3000.0, 3000.0), rng.uniform(-10.0, 10.0)
        h0 = rng.uniform(-1.2 * h_max, 1.2 * h_max)
        n, step = int(rng.integers(2, 30)), rng.uniform(0.05, 4.0)
        turn = math.inf if rng.random() < 0.3 else rng.uniform(0.0, 0.2)
        boxes = potential.reach_boxes(x0, y0, h0, n, step, turn, h_max)
        for got, want in zip(
            boxes, _reach_boxes_numpy(x0, y0, h0, n, step, turn, h_max), strict=True
        ):
            np.testing.assert_allclose(got, want, rtol=0.0, atol=2e-9 + 1e-9 * abs(x0))
        for _ in range(5):
            x, y, h = x0, y0, h0
            for k in range(n):
                if k:
                    x += step * math.cos(h)
                    y += step * math.sin(h)
                    target = rng.choice([-h_max, h_max, rng.uniform(-h_max, h_max)])
                    h += max(-turn, min(turn, target - h))
                assert boxes[0][k] <= x <= boxes[1][k]
                assert boxes[2][k] <= y <= boxes[3][k]
