"""The drivable sets' additions to the paper's planners, on hand-made snapshots (no SUMO).

Each test shows the paper set (``controllers/paper``) doing what the review found and the
drivable default (``controllers/pf-*.yaml``) doing what a highway driver must.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from oapp_sumo.config.parameter_sets import resolve_planner
from oapp_sumo.core import rss
from oapp_sumo.core.perception import Label
from oapp_sumo.core.potential import (
    FieldParams,
    Obstacles,
    RoadCorridor,
    RoadGeometry,
    net_force,
    route_force,
)
from oapp_sumo.planning import planner as pl

ROAD = RoadGeometry()


def _planner(name: str) -> pl.Planner:
    p = resolve_planner(name).make_planner()
    p.reset()
    return p


def _obstacles(*rows: tuple[float, float, float]) -> pl.PerceivedObstacles:
    """Obstacles from (x, y, vx) rows, 4.5 m x 1.8 m, visible, no lateral speed."""
    n = len(rows)
    a = np.array(rows, float).reshape(n, 3)
    return pl.PerceivedObstacles(
        ids=tuple(f"v{i}" for i in range(n)),
        x_m=a[:, 0],
        y_m=a[:, 1],
        vx_mps=a[:, 2],
        vy_mps=np.zeros(n),
        length_m=np.full(n, 4.5),
        width_m=np.full(n, 1.8),
        labels=np.full(n, Label.VISIBLE, np.int8),
    )


def _input(
    obstacles: pl.PerceivedObstacles | None = None,
    speed: float = 30.0,
    road: RoadGeometry = ROAD,
    **kw: object,
) -> pl.PlannerInput:
    ego = pl.EgoState(x_m=0.0, y_m=0.0, yaw_rad=0.0, speed_mps=speed)
    return pl.PlannerInput(0.0, ego, obstacles or pl.PerceivedObstacles.empty(), road, **kw)


# -- RSS: the largest safe following speed --------------------------------------------------
def test_max_safe_speed_inverts_the_longitudinal_safe_distance() -> None:
    p = rss.RSSParams()
    for v_rear, v_front in ((30.0, 27.0), (10.0, 0.0), (26.0, 30.0)):
        gap = rss.longitudinal_safe_distance(v_rear, v_front, p)
        assert rss.max_safe_speed(gap, v_front, p) == pytest.approx(v_rear, rel=1e-9)
    assert rss.max_safe_speed(126.469, 27.0, p) == pytest.approx(30.0, abs=1e-3)  # the note
    assert rss.max_safe_speed(1.0, 0.0, p) == 0.0  # even standing is too close
    np.testing.assert_allclose(
        rss.max_safe_speed(np.array([50.0, 100.0]), np.array([20.0, 20.0]), p),
        [17.5998008, 24.5936131],
        rtol=1e-6,
    )


# -- cause 3: a desired speed -----------------------------------------------------------------
@pytest.mark.parametrize("name", ["pf-cs", "pf-sp", "pf-oapp"])
def test_the_ego_accelerates_from_standstill_to_its_desired_speed(name: str) -> None:
    paper = _planner(f"paper-{name}").plan(_input(speed=0.0, desired_speed_mps=30.0))
    assert paper.speed_ref_mps == pytest.approx(0.0, abs=1e-9)  # the paper holds 0 m/s
    out = _planner(name).plan(_input(speed=0.0, desired_speed_mps=30.0))
    assert out.speed_ref_mps > 1.0
    assert out.diagnostics.accel_des_mps2 > 1.0
    # a standing ego still gets distinct waypoints (the controller needs them)
    assert np.all(np.diff(out.path.x_m) > 0)


def test_the_desired_speed_caps_the_reference() -> None:
    out = _planner("pf-oapp").plan(_input(speed=30.0, desired_speed_mps=20.0))
    assert out.speed_ref_mps < 30.0
    assert out.speed_ref_mps >= 20.0


# -- cause 4: the field cannot brake; obstacles behind push forward ---------------------------
def test_the_floor_brakes_for_a_slow_leader_cutting_in() -> None:
    # A car 20 m ahead at 20 m/s moving into the ego's lane (laterally RSS-unsafe).
    ob = pl.PerceivedObstacles(
        ids=("lead",),
        x_m=np.array([20.0 + 4.5]),
        y_m=np.array([1.0]),
        vx_mps=np.array([20.0]),
        vy_mps=np.array([-1.0]),
        length_m=np.array([4.5]),
        width_m=np.array([1.8]),
        labels=np.array([Label.VISIBLE], np.int8),
    )
    paper = _planner("paper-pf-sp").plan(_input(ob, desired_speed_mps=30.0))
    out = _planner("pf-sp").plan(_input(ob, desired_speed_mps=30.0))
    assert out.speed_ref_mps < paper.speed_ref_mps
    assert out.diagnostics.accel_des_mps2 <= -rss.RSSParams().brake_min_mps2 + 1e-9
    cs = _planner("pf-cs").plan(_input(ob, desired_speed_mps=30.0))  # fair to PF-CS too
    assert cs.speed_ref_mps < 30.0


def test_a_follower_does_not_push_the_ego_into_its_leader() -> None:
    # Leader and follower 10 m away in the ego's lane, both at the ego's speed: in the paper
    # their forces cancel; with the floor the follower exerts none and the leader brakes.
    ob = _obstacles((10.0 + 4.5, 0.0, 30.0), (-10.0 - 4.5, 0.0, 30.0))
    paper = _planner("paper-pf-sp").plan(_input(ob))
    out = _planner("pf-sp").plan(_input(ob, desired_speed_mps=30.0))
    assert paper.speed_ref_mps == pytest.approx(30.0, abs=0.05)
    assert out.speed_ref_mps < 29.0


# -- cause 5: vehicles behind push the ego off its lane ---------------------------------------
def test_a_truck_behind_in_the_ego_lane_exerts_no_force() -> None:
    truck = pl.PerceivedObstacles(
        ids=("truck",),
        x_m=np.array([-45.0]),
        y_m=np.array([0.3]),
        vx_mps=np.array([36.0]),
        vy_mps=np.array([0.0]),
        length_m=np.array([12.0]),
        width_m=np.array([2.5]),
        labels=np.array([Label.VISIBLE], np.int8),
    )
    paper = _planner("paper-pf-oapp").plan(_input(truck))
    out = _planner("pf-oapp").plan(_input(truck, desired_speed_mps=30.0))
    assert abs(paper.diagnostics.force_obstacles_y) > 0.1  # the review's finding
    assert out.diagnostics.force_obstacles_y == 0.0
    assert out.diagnostics.force_obstacles_x == 0.0
    assert np.allclose(out.path.y_m, 0.0, atol=1e-9)


# -- route following and per-point cross-sections ---------------------------------------------
def test_route_force_pulls_towards_the_target_lane_and_saturates() -> None:
    p = FieldParams(route_force=1.0, route_width_m=1.0)
    road = RoadGeometry(target_y_m=3.5, route_pull=0.5, open_boundaries=(0,))
    assert route_force(0.0, road, p) == pytest.approx(0.5 * math.tanh(3.5))
    assert route_force(3.5, road, p) == 0.0
    assert route_force(0.0, RoadGeometry(), p) == 0.0  # no target: no pull
    assert route_force(0.0, road, FieldParams()) == 0.0  # the paper's field: off
    # the open divider carries no ridge: only the edge markings and the other divider remain
    assert list(road.marking_y_m(include_edges=True)) == [-1.75, 5.25, 8.75]
    closed = net_force(0.0, 1.5, road, 1.8, Obstacles.empty(), FieldParams())
    opened = net_force(0.0, 1.5, road, 1.8, Obstacles.empty(), p)
    assert abs(closed.divider_y) > 0.1 and abs(opened.divider_y) < 1e-4  # paper: never open
    f = net_force(0.0, 0.5, road, 1.8, Obstacles.empty(), p)
    assert f.route_y == pytest.approx(0.5 * math.tanh(3.0))
    assert f.fy == pytest.approx(f.edge_y + f.divider_y + f.route_y)


def test_lanes_of_different_widths_and_counts_along_the_path() -> None:
    narrow = RoadGeometry(
        y_lower_m=-1.6, y_upper_m=8.0, lane_width_m=3.2, boundaries_y_m=(-1.6, 1.6, 4.8, 8.0)
    )
    assert narrow.lane_count == 3
    np.testing.assert_allclose(narrow.lane_centers_y_m, [0.0, 3.2, 6.4])
    assert narrow.lane_index(3.0) == 1
    # the lane the ego is in ends 10 m ahead: the road edge closes in on the path there
    ends = RoadGeometry(y_lower_m=1.75, y_upper_m=8.75, lane_width_m=3.5)
    corridor = RoadCorridor((0.0, 10.0), (ROAD, ends))
    assert corridor.at(5.0) is ROAD and corridor.at(12.0) is ends
    planner = _planner("pf-oapp")
    out = planner.plan(_input(road=ROAD, corridor=corridor, desired_speed_mps=30.0))
    assert out.path.y_m[-1] > 0.5  # pushed towards the lanes that go on
    with pytest.raises(ValueError, match="boundaries_y_m"):
        RoadGeometry(boundaries_y_m=(0.0, -1.0))


def test_the_end_of_a_lane_to_leave_slows_the_ego() -> None:
    free = _planner("pf-oapp").plan(_input(desired_speed_mps=30.0))
    end = _planner("pf-oapp").plan(_input(desired_speed_mps=30.0, lane_end_m=40.0))
    assert end.speed_ref_mps < free.speed_ref_mps
    paper = _planner("paper-pf-oapp").plan(_input(desired_speed_mps=30.0, lane_end_m=40.0))
    assert paper.speed_ref_mps == pytest.approx(30.0, abs=0.05)


@pytest.mark.parametrize("name", ["pf-cs", "pf-sp", "pf-oapp"])
def test_drivable_and_paper_sets_differ_only_in_documented_keys(name: str) -> None:
    drivable = resolve_planner(name).resolved()
    paper = resolve_planner(f"paper-{name}").resolved()
    documented = {
        ("planner", "max_lateral_accel_mps2"),
        ("planner", "desired_speed_gain_per_s"),
        ("planner", "rss_floor"),
        ("planner", "rss_lateral_response"),
        ("field", "route_force"),
    }
    diff = set()
    for key in ("name", "perception", "controller", "vehicle"):
        assert drivable[key] == paper[key], key
    for section, values in drivable["planner"].items():
        if isinstance(values, dict):
            diff |= {(section, k) for k in values if values[k] != paper["planner"][section][k]}
        elif values != paper["planner"][section]:
            diff.add(("planner", section))
    assert diff == documented
