"""Phantom vehicles in the blind area (oapp_sumo.core.phantom) and pf-oapp-anticipate.

The numbers are derived by hand in the comments: sensor at the origin, lanes of 3.5 m with
centres 0, 3.5, 7 (lane 0 the ego's), a truck 12 m x 2.5 m centred at (30, 3.5), phantoms
4.5 m x 1.8 m.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from oapp_sumo.config.parameter_sets import resolve_planner
from oapp_sumo.core import rss
from oapp_sumo.core.phantom import (
    PhantomParams,
    brake_min_speed_bound,
    hidden_interval,
    phantom_speed_bound,
    place_phantoms,
)
from oapp_sumo.core.potential import RoadGeometry
from oapp_sumo.planning.anticipate import AnticipatingPlanner
from oapp_sumo.planning.planner import EgoState, PerceivedObstacles, PFPlanner, PlannerInput

LANES = np.array([0.0, 3.5, 7.0])
PARAMS = PhantomParams(clearance_m=1.0)


def _planners(**off: object) -> tuple[PFPlanner, AnticipatingPlanner, AnticipatingPlanner]:
    """PF-OAPP, pf-oapp-anticipate, and pf-oapp-anticipate with the phantom keys ``off``."""
    ant = resolve_planner("pf-oapp-anticipate").make_planner()
    changed = AnticipatingPlanner(ant.config, dataclasses.replace(ant.phantom_params, **off))
    return resolve_planner("pf-oapp").make_planner(), ant, changed


def test_hidden_interval_of_a_box_ahead_on_a_farther_line():
    # box x 20..30, y 2..3; line y = 4: t = y/4 in [0.5, 0.75]; lo = 20/0.75, hi = 30/0.5
    lo, hi = hidden_interval(0.0, 0.0, (20.0, 30.0), (2.0, 3.0), 4.0)
    assert lo == pytest.approx(80.0 / 3.0)
    assert hi == pytest.approx(60.0)


def test_hidden_interval_none_for_lines_on_the_near_or_other_side():
    assert hidden_interval(0.0, 0.0, (20.0, 30.0), (2.0, 3.0), 1.0) is None  # in between
    assert hidden_interval(0.0, 0.0, (20.0, 30.0), (2.0, 3.0), -4.0) is None  # other side


def test_hidden_interval_of_a_leader_in_the_sensors_lane_is_unbounded():
    # box y -0.9..0.9 spans the sensor's Y: t in [0, 0.9/3.5]; lo = 20 * 3.5/0.9, hi = inf
    lo, hi = hidden_interval(0.0, 0.0, (20.0, 24.5), (-0.9, 0.9), 3.5)
    assert lo == pytest.approx(20.0 * 3.5 / 0.9)
    assert hi == math.inf


def test_hidden_interval_of_a_box_beside_the_sensor():
    # box x -5..5, y 2..3, line 4: t in [0.5, 0.75]: lo = -5/0.5, hi = 5/0.5
    lo, hi = hidden_interval(0.0, 0.0, (-5.0, 5.0), (2.0, 3.0), 4.0)
    assert (lo, hi) == pytest.approx((-10.0, 10.0))


def _truck(extra=()):
    rows = [(30.0, 3.5, 20.0, 12.0, 2.5), *extra]
    x, y, v, length, w = (np.array(c) for c in zip(*rows, strict=True))
    return x, y, v, length, w


def test_phantoms_behind_a_truck_in_the_middle_lane():
    x, y, v, length, w = _truck()
    ph = place_phantoms(0.0, 0.0, 2.25, 0, LANES, x, y, v, length, w, PARAMS, 33.0)
    by_lane = {int(k): float(r) for k, r in zip(ph.lane, ph.rear_x_m, strict=True)}
    # lane 1: hidden on both side lines (y 2.6, 4.4) for x in [24, 36 * 2.6/2.25 = 41.6];
    # the truck's own box and clearance push the rear to 36 + 1 = 37; 37 + 4.5 <= 41.6 fits
    assert by_lane[1] == pytest.approx(37.0)
    # lane 2: the near side of the hidden area on the far side line y = 7.9 is the ray
    # through the truck's corner (24, 4.75): 24 * 7.9 / 4.75
    assert by_lane[2] == pytest.approx(24.0 * 7.9 / 4.75)
    assert 0 not in by_lane  # never in the ego's lane
    assert np.all(ph.speed_mps == 20.0)  # the occluder's speed
    lane_speed = place_phantoms(
        0.0, 0.0, 2.25, 0, LANES, x, y, v, length, w, PhantomParams(speed_source="lane"), 33.0
    )
    assert np.all(lane_speed.speed_mps == 33.0)


def test_a_car_too_near_to_hide_behind_casts_no_phantom():
    # sensor 10 m behind the truck's front (at x = 26): lane 1 is hidden for x in
    # [36, 26 + 10 * 2.6/2.25 = 37.56], shorter than a car: no phantom there
    x, y, v, length, w = _truck()
    ph = place_phantoms(26.0, 0.0, 26.0, 0, LANES, x, y, v, length, w, PARAMS, 33.0)
    assert 1 not in set(ph.lane.tolist())


def test_phantoms_keep_clear_of_perceived_cars_and_are_dropped_if_no_longer_hidden():
    # a car (4.5 x 1.8) at (40, 3.5) in lane 1, just ahead of the truck: the lane-1 phantom
    # would have to start at 42.25 + 1 > 41.6 - 4.5: none. The lane-2 phantom may not cross
    # lane 1 through that car: moved from 39.92 to 42.25 + 1 = 43.25 (still hidden, <= 97.6)
    x, y, v, length, w = _truck([(40.0, 3.5, 20.0, 4.5, 1.8)])
    ph = place_phantoms(0.0, 0.0, 2.25, 0, LANES, x, y, v, length, w, PARAMS, 33.0)
    lanes = ph.lane.tolist()
    assert 1 not in lanes
    lane2 = ph.rear_x_m[ph.lane == 2]
    assert float(lane2.min()) == pytest.approx(43.25)
    # the car's own shadow on lane 2 starts at 37.75 * 7.9 / 4.4 on the far side line
    assert np.any(np.isclose(lane2, 37.75 * 7.9 / 4.4))


def test_phantoms_vanish_when_nothing_hides_and_behind_the_ego():
    z = np.zeros(0)
    assert len(place_phantoms(0.0, 0.0, 2.25, 0, LANES, z, z, z, z, z, PARAMS, 33.0)) == 0
    # the same truck 60 m behind: its shadow lies behind the ego
    x, y, v, length, w = _truck()
    ph = place_phantoms(90.0, 0.0, 92.25, 0, LANES, x, y, v, length, w, PARAMS, 33.0)
    assert len(ph) == 0


def test_lanes_each_side_limits_the_lanes():
    x, y, v, length, w = _truck()
    one = PhantomParams(lanes_each_side=1, clearance_m=1.0)
    ph = place_phantoms(0.0, 0.0, 2.25, 0, LANES, x, y, v, length, w, one, 33.0)
    assert set(ph.lane.tolist()) == {1}


def test_brake_min_bound_by_hand():
    # rho = 1 s, b_min = 4: g = 16 m gives dv = 4 (sqrt(1 + 8) - 1) = 8 m/s
    p = rss.RSSParams(response_time_s=1.0, brake_min_mps2=4.0)
    assert brake_min_speed_bound(16.0, 10.0, p) == pytest.approx(18.0)
    assert brake_min_speed_bound(0.0, 10.0, p) == pytest.approx(10.0)
    assert brake_min_speed_bound(-3.0, 10.0, p) == pytest.approx(10.0)
    # at the bound the ego needs exactly the gap: dv rho + dv^2 / (2 b_min) = g
    g = np.array([5.0, 30.0, 80.0])
    dv = brake_min_speed_bound(g, 20.0, p) - 20.0
    assert dv * 1.0 + dv**2 / 8.0 == pytest.approx(g)


def test_rss_criterion_is_stricter_and_is_rss_max_safe_speed():
    p = rss.DEFAULT_RSS_PARAMS
    g = np.array([10.0, 40.0, 120.0])
    strict = phantom_speed_bound(g, 20.0, "rss", p)
    assert strict == pytest.approx(rss.max_safe_speed(g, 20.0, p))
    assert np.all(strict < phantom_speed_bound(g, 20.0, "brake_min", p))


def test_phantom_params_are_validated():
    with pytest.raises(ValueError, match=r"PhantomParams\.criterion"):
        PhantomParams(criterion="maybe")
    with pytest.raises(ValueError, match=r"PhantomParams\.lanes_each_side"):
        PhantomParams(lanes_each_side=0)
    with pytest.raises(ValueError, match=r"PhantomParams\.length_m"):
        PhantomParams(length_m=0.0)


def _input(obstacles: PerceivedObstacles) -> PlannerInput:
    ego = EgoState(x_m=0.0, y_m=0.0, yaw_rad=0.0, speed_mps=30.0)
    return PlannerInput(0.0, ego, obstacles, RoadGeometry(), desired_speed_mps=30.0)


def _truck_obstacle() -> PerceivedObstacles:
    return PerceivedObstacles(
        ids=("truck",),
        x_m=np.array([30.0]),
        y_m=np.array([3.5]),
        vx_mps=np.array([20.0]),
        vy_mps=np.array([0.0]),
        length_m=np.array([12.0]),
        width_m=np.array([2.5]),
        labels=np.array([0], np.int8),
    )


BRAKE_MIN_SET = "oapp_sumo/data/controllers/pf-oapp-anticipate-brake-min.yaml"


def test_anticipate_only_bounds_the_speed_never_the_force():
    from pathlib import Path

    oapp = resolve_planner("pf-oapp").make_planner()
    root = Path(__file__).resolve().parents[1]
    ant = resolve_planner(str(root / BRAKE_MIN_SET)).make_planner()
    assert isinstance(ant, AnticipatingPlanner)
    a = oapp.plan(_input(_truck_obstacle()))
    b = ant.plan(_input(_truck_obstacle()))
    # same field: no lateral (or any) force from phantoms
    assert b.diagnostics.fy == a.diagnostics.fy
    assert b.diagnostics.fx == a.diagnostics.fx
    assert b.diagnostics.extra["phantoms"] >= 1
    bound = b.diagnostics.extra["phantom_speed_bound_mps"]
    # sensor at x = 2.2 (ahead of the CoG): lane 1 ahead of the truck is hidden only up to
    # 2.2 + 33.8 * 2.6/2.25 = 41.26 < 37 + 4.5: no phantom there; lane 2's starts at
    # 2.2 + 21.8 * 7.9/4.75 (past the truck's front + 1 m: not moved); gap g from the front
    # bumper (2.25), bound 20 + 4 (sqrt(1 + g/2) - 1)
    gap = 2.2 + 21.8 * 7.9 / 4.75 - 2.25
    assert bound == pytest.approx(20.0 + 4.0 * (math.sqrt(1.0 + 2.0 * gap / 4.0) - 1.0))
    assert b.diagnostics.extra["phantoms"] == 1
    # 33.5 m/s allowed, the ego at 30: the bound does not bind yet
    assert b.speed_ref_mps == a.speed_ref_mps
    # truck at 15 (front 21): lane 2's phantom would start at 2.2 + 6.8 * 7.9/4.75 = 13.5 but
    # may not cross lane 1 through the truck: moved to 22, g = 19.75, bound 29.19 m/s. It
    # binds: v_ref = max(bound, v - 3 m/s^2 x T) with T = speed.sample_time_s = 0.5 s
    near = dataclasses_replace_x(_truck_obstacle(), 15.0)
    a2, b2 = oapp.plan(_input(near)), ant.plan(_input(near))
    assert b2.diagnostics.fy == a2.diagnostics.fy
    assert b2.speed_ref_mps < a2.speed_ref_mps
    bound2 = 20.0 + 4.0 * (math.sqrt(1.0 + 2.0 * 19.75 / 4.0) - 1.0)
    assert b2.diagnostics.extra["phantom_speed_bound_mps"] == pytest.approx(bound2)
    assert b2.speed_ref_mps == pytest.approx(max(bound2, 30.0 - 3.0 * 0.5))
    # 3 m closer still (truck at 12, phantom at 19, g = 16.75): the deceleration limit binds
    far_below = ant.plan(_input(dataclasses_replace_x(_truck_obstacle(), 12.0)))
    assert far_below.diagnostics.extra["phantom_speed_bound_mps"] < 28.5
    assert far_below.speed_ref_mps == pytest.approx(28.5)


def dataclasses_replace_x(ob: PerceivedObstacles, x_m: float) -> PerceivedObstacles:
    return dataclasses.replace(ob, x_m=np.array([x_m]))


def test_anticipate_equals_oapp_without_occluders():
    oapp = resolve_planner("pf-oapp").make_planner()
    ant = resolve_planner("pf-oapp-anticipate").make_planner()
    a = oapp.plan(_input(PerceivedObstacles.empty()))
    b = ant.plan(_input(PerceivedObstacles.empty()))
    assert b.speed_ref_mps == a.speed_ref_mps
    assert np.array_equal(b.path.y_m, a.path.y_m)
    assert b.diagnostics.extra["phantoms"] == 0


@pytest.mark.sumo
def test_cli_runs_pf_oapp_anticipate(tmp_path) -> None:
    import json
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "out"
    scenario = str(root / "scenarios/paper-occlusion.yaml")
    args = ["run", scenario, "--planner", "pf-oapp-anticipate", "--out", str(out), "--end", "3"]
    proc = subprocess.run(
        [sys.executable, "-m", "oapp_sumo.cli.main", *args, "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["planner"] == "pf-oapp-anticipate"
    config = (out / "config.yaml").read_text()
    assert "phantoms:" in config and "criterion: rss_response" in config


def test_rss_response_criterion_is_rss_plus_one_step_of_brake_min():
    # RSS-safe within one planner step T = 0.5 s of braking at b_min = 4: 2 m/s above v_safe
    p = rss.DEFAULT_RSS_PARAMS
    g = np.array([10.0, 40.0, 120.0])
    loose = phantom_speed_bound(g, 20.0, "rss_response", p, 0.5)
    assert loose == pytest.approx(rss.max_safe_speed(g, 20.0, p) + 2.0)


def test_default_set_uses_rss_response():
    ant = resolve_planner("pf-oapp-anticipate").make_planner()
    assert ant.phantom_params.criterion == "rss_response"
    # truck at 30 (lane-2 phantom gap as in the brake_min test): bound v_safe(g, 20) + 4 * 0.5
    b = ant.plan(_input(_truck_obstacle()))
    gap = 2.2 + 21.8 * 7.9 / 4.75 - 2.25
    expected = rss.max_safe_speed(gap, 20.0, ant.config.rss) + 2.0
    assert b.diagnostics.extra["phantom_speed_bound_mps"] == pytest.approx(expected)
    assert b.speed_ref_mps == pytest.approx(max(expected, 30.0 - 3.0 * 0.5))


# --- rules 9-10: phantoms behind and beside the ego -------------------------------------
# A truck 12 m x 2.5 m beside the ego, centred at (-2, 3.5): box x -8..4, y 2.25..4.75;
# sensor at the origin, the ego's front bumper at 0 and its rear at -4.5.


def _beside(v_mps: float = 22.0):
    return (np.array([c]) for c in (-2.0, 3.5, v_mps, 12.0, 2.5))


def test_phantom_behind_a_truck_beside_the_ego_by_hand():
    x, y, v, length, w = _beside()
    ph = place_phantoms(0.0, 0.0, 0.0, 0, LANES, x, y, v, length, w, PARAMS, 33.0, -4.5)
    # lane 2, side lines 6.1 and 7.9: t_min = 2.25 / y_L, so the shadow is
    # [-8 * 6.1/2.25, 4 * 6.1/2.25] = [-21.69, 10.84] on 6.1 (the tighter one on both ends)
    # behind: front at min(10.84, 0) = 0, but the truck (in lane 1, crossed) is in its way:
    # moved back to -8 - 1 = -9, rear -13.5 >= -21.69: kept
    # ahead: rear at max(-21.69, 0) = 0, moved past the truck to 4 + 1 = 5; 9.5 <= 10.84
    # lane 1, side lines 2.6 and 4.4: [-8 * 2.6/2.25, 4 * 2.6/2.25] = [-9.24, 4.62]: behind,
    # moved back to -9, rear -13.5 < -9.24: dropped; ahead, 5 + 4.5 > 4.62: dropped
    assert ph.lane.tolist() == [2, 2]
    assert ph.behind.tolist() == [True, False]
    assert ph.rear_x_m == pytest.approx([-13.5, 5.0])
    assert np.all(ph.speed_mps == 22.0)  # rule 5: the occluder's speed
    # the reach: its front is 9 - 4.5 = 4.5 m behind the ego's rear bumper
    near = PhantomParams(clearance_m=1.0, behind_m=4.4)
    ph = place_phantoms(0.0, 0.0, 0.0, 0, LANES, x, y, v, length, w, near, 33.0, -4.5)
    assert ph.behind.tolist() == [False]
    # none without behind_m or without the ego's rear bumper
    off = PhantomParams(clearance_m=1.0, behind_m=0.0)
    ph = place_phantoms(0.0, 0.0, 0.0, 0, LANES, x, y, v, length, w, off, 33.0, -4.5)
    assert ph.behind.tolist() == [False]
    ph = place_phantoms(0.0, 0.0, 0.0, 0, LANES, x, y, v, length, w, PARAMS, 33.0)
    assert ph.behind.tolist() == [False]


def test_phantom_behind_a_truck_behind_the_ego():
    # the same truck 20 m further back (x -28..-16): lane 2's shadow on 6.1 is
    # [-28 * 6.1/2.25, -16 * 6.1/4.75] = [-75.9, -20.5], on 7.9 [-98.3, -26.6]: [-75.9, -26.6]
    # front at -26.6: the car -31.1..-26.6 would cross lane 1 through the truck (-29..-15
    # with clearance): moved back to -28 - 1 = -29, rear -33.5 >= -75.9. Lane 1: the
    # shadow [-28 * 2.6/2.25, -16] = [-32.4, -16] holds no car behind -29 (rear -33.5)
    x, y, v, length, w = _beside()
    x = x - 20.0
    ph = place_phantoms(0.0, 0.0, 0.0, 0, LANES, x, y, v, length, w, PARAMS, 33.0, -4.5)
    assert ph.behind.tolist() == [True]
    assert float(ph.rear_x_m[0]) == pytest.approx(-33.5)
    # ahead of the ego nothing: the whole shadow is behind it
    assert ph.lane.tolist() == [2]


def test_rear_speed_floor_by_hand():
    from oapp_sumo.core.phantom import Phantoms, rear_speed_floor

    # ego rear bumper at -2.25, centre y 0, width 1.8; phantoms 4.5 x 1.8, v_lat 3.5 m/s.
    # lane 2 (y 7): side gap 7 - 1.8 = 5.2 m; lane 1 (y 3.5): 1.7 m
    ph = Phantoms(
        np.array([-11.5, -40.0, -20.0, 5.0]),
        np.array([7.0, 7.0, 3.5, 7.0]),
        np.array([22.0, 30.0, 25.0, 30.0]),
        np.array([2, 2, 1, 2]),
        np.array([0, 1, 2, 0]),
        np.array([True, True, True, False]),
    )
    # g_b = -2.25 - (rear + 4.5): 4.75, 33.25, 13.25 m; floors 22 - 4.75 * 3.5/5.2 = 18.80,
    # 30 - 33.25 * 3.5/5.2 = 7.62, 25 - 13.25 * 3.5/1.7 = -2.28; the one ahead does not count
    floor = rear_speed_floor(ph, -2.25, 0.0, 1.8, PARAMS)
    assert floor == pytest.approx(22.0 - 4.75 * 3.5 / 5.2)
    # beside the ego (rear -5.75, front -1.25: 1 m ahead of its rear bumper): faster than it
    beside = Phantoms(np.array([-5.75, -40.0, -20.0, 5.0]), *ph[1:])
    assert rear_speed_floor(beside, -2.25, 0.0, 1.8, PARAMS) == pytest.approx(
        22.0 + 1.0 * 3.5 / 5.2
    )
    # a slower lane change raises the floor: v_lat 1.75 m/s halves g_b v_lat / s_y
    slow = PhantomParams(clearance_m=1.0, lateral_speed_mps=1.75)
    assert rear_speed_floor(ph, -2.25, 0.0, 1.8, slow) == pytest.approx(22.0 - 4.75 * 1.75 / 5.2)
    assert rear_speed_floor(Phantoms.empty(), -2.25, 0.0, 1.8, PARAMS) is None


def _beside_input(v_truck_mps: float) -> PlannerInput:
    ego = EgoState(x_m=0.0, y_m=0.0, yaw_rad=0.0, speed_mps=20.0)
    ob = PerceivedObstacles(
        ids=("truck",),
        x_m=np.array([0.0]),
        y_m=np.array([3.5]),
        vx_mps=np.array([v_truck_mps]),
        vy_mps=np.array([0.0]),
        length_m=np.array([12.0]),
        width_m=np.array([2.5]),
        labels=np.array([0], np.int8),
    )
    return PlannerInput(0.0, ego, ob, RoadGeometry(), desired_speed_mps=30.0)


def test_phantoms_ahead_may_not_slow_the_ego_into_the_path_of_a_phantom_beside():
    oapp, ant, ahead_only = _planners(behind_m=0.0)
    assert (ant.phantom_params.behind_m, ant.phantom_params.lateral_speed_mps) == (50.0, 3.5)
    # ego CoG at 0 (bumpers +-2.25) at 20 m/s, sensor at 2.2, a truck x -6..6 in lane 1.
    # Lane 2's shadow (line 6.1): [2.2 - 8.2 * 6.1/2.25, 2.2 + 3.8 * 6.1/2.25] =
    # [-20.03, 12.50]. Ahead: moved past the truck to 7, gap 7 - 2.25 = 4.75 m; the bound
    # v_safe(4.75, v_truck) + 2 is far below 20 m/s, so the floor is 20 - 3 x 0.5 = 18.5.
    # Behind: moved back to -7, rear -11.5 >= -20.03: g_b = -2.25 + 7 = 4.75 m, side gap
    # 5.2 m, so the rear floor is v_truck - 4.75 * 3.5 / 5.2 = v_truck - 3.197.
    # PF-OAPP's own reference here is 20 + 3.5 x 0.5 = 21.75 m/s.
    inp = _beside_input(22.0)
    a, b, c = oapp.plan(inp), ant.plan(inp), ahead_only.plan(inp)
    bound = rss.max_safe_speed(4.75, 22.0, ant.config.rss) + 2.0
    assert c.diagnostics.extra["phantom_speed_bound_mps"] == pytest.approx(bound)
    assert bound < 18.5 < a.speed_ref_mps == pytest.approx(21.75)
    assert c.speed_ref_mps == pytest.approx(18.5)  # ahead only: slows down beside the truck
    assert c.diagnostics.extra["phantoms_behind"] == 0
    # rule 10: not below 22 - 3.197 = 18.80, where a cut-in from behind the truck lands behind
    floor = 22.0 - 4.75 * 3.5 / 5.2
    assert b.diagnostics.extra["phantoms_behind"] == 1
    assert b.diagnostics.extra["phantom_rear_floor_mps"] == pytest.approx(floor)
    assert b.speed_ref_mps == pytest.approx(floor)
    assert b.diagnostics.fy == a.diagnostics.fy  # still no force
    # a truck at 27 m/s: the floor 23.80 is above PF-OAPP's 21.75, which stays the reference
    # (never faster than PF-OAPP)
    fast = _beside_input(27.0)
    a1, b1 = oapp.plan(fast), ant.plan(fast)
    assert b1.diagnostics.extra["phantom_rear_floor_mps"] == pytest.approx(27.0 - 3.197, abs=1e-3)
    assert b1.speed_ref_mps == a1.speed_ref_mps
    # a truck at 15 m/s: the floor 11.80 is below 18.5 and changes nothing
    slow = _beside_input(15.0)
    b2, c2 = ant.plan(slow), ahead_only.plan(slow)
    assert b2.diagnostics.extra["phantom_rear_floor_mps"] == pytest.approx(15.0 - 3.197, abs=1e-3)
    assert b2.speed_ref_mps == pytest.approx(c2.speed_ref_mps) == pytest.approx(18.5)


def test_cut_in_floor_by_hand():
    from oapp_sumo.core.phantom import behind_mask, cut_in_floor

    # the study's side collision (k25 seed 0, without rule 10): a car seen in lane 2 (y 7),
    # 1.8 m wide, front 9.35 m behind the ego's rear bumper (-2.25), at 28.6 m/s: side gap
    # 7 - 1.8 = 5.2 m, so it lands behind the ego only if the ego drives at least
    # 28.6 - 9.35 * 3.5 / 5.2 = 22.31 m/s (the ego was braking from 20.3 m/s)
    floor = cut_in_floor([-11.6], [7.0], [1.8], [28.6], -2.25, 0.0, 1.8, 3.5)
    assert floor == pytest.approx(28.6 - 9.35 * 3.5 / 5.2)
    # overlapping sideways: its own speed behind the ego, inf beside it
    assert cut_in_floor([-3.0], [1.0], [1.8], [25.0], -2.25, 0.0, 1.8, 3.5) == 25.0
    assert cut_in_floor([0.0], [1.0], [1.8], [25.0], -2.25, 0.0, 1.8, 3.5) == math.inf
    assert cut_in_floor([], [], [], [], -2.25, 0.0, 1.8, 3.5) is None
    # which perceived cars count: other lanes within lanes_each_side, front at or behind the
    # ego's front (2.25) and at most behind_m (50) behind its rear (-2.25)
    fronts = np.array([-10.0, -10.0, 3.0, -52.0, -52.5, 2.25, -10.0])
    lanes = np.array([2, 0, 1, 1, 1, 1, 3])
    got = behind_mask(fronts, lanes, 2.25, -2.25, 0, PARAMS)
    assert got.tolist() == [True, False, False, True, False, True, False]
    off = PhantomParams(behind_m=0.0)
    assert not behind_mask(fronts, lanes, 2.25, -2.25, 0, off).any()


def _slow_truck_and_car_behind_input() -> PlannerInput:
    """The slow truck beside the ego (``_beside_input(15.0)``) and a car seen in lane 2 at
    x = -12 (front -9.75 m, 7.5 m behind the ego's rear bumper) at 26 m/s."""
    base = _beside_input(15.0)
    ob = base.obstacles
    car = PerceivedObstacles(
        ids=(*ob.ids, "car"),
        x_m=np.append(ob.x_m, -12.0),
        y_m=np.append(ob.y_m, 7.0),
        vx_mps=np.append(ob.vx_mps, 26.0),
        vy_mps=np.append(ob.vy_mps, 0.0),
        length_m=np.append(ob.length_m, 4.5),
        width_m=np.append(ob.width_m, 1.8),
        labels=np.append(ob.labels, np.int8(0)),
    )
    return PlannerInput(0.0, base.ego, car, RoadGeometry(), desired_speed_mps=30.0)


def test_a_perceived_car_behind_also_raises_the_floor():
    ant = resolve_planner("pf-oapp-anticipate").make_planner()
    oapp = resolve_planner("pf-oapp").make_planner()
    # the slow truck of the test above (floor of the phantoms ahead 18.5 m/s, rear phantom
    # 11.80) and a car seen in lane 2 at x = -12 (front -9.75, g_b = 7.5 m) at 26 m/s:
    # 26 - 7.5 * 3.5 / 5.2 = 20.95 m/s, below PF-OAPP's reference (the car's own shadow on
    # lane 2 is just its box, so it adds no phantom)
    inp = _slow_truck_and_car_behind_input()
    a, b = oapp.plan(inp), ant.plan(inp)
    floor = 26.0 - 7.5 * 3.5 / 5.2
    assert b.diagnostics.extra["phantoms_behind"] == 1
    assert b.diagnostics.extra["phantom_rear_floor_mps"] == pytest.approx(floor)
    assert 18.5 < floor < a.speed_ref_mps
    assert b.speed_ref_mps == pytest.approx(floor)
    assert b.diagnostics.fy == a.diagnostics.fy


def test_ahead_only_set_is_the_planner_without_rules_9_10():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    path = root / "oapp_sumo/data/controllers/pf-oapp-anticipate-ahead-only.yaml"
    ahead = resolve_planner(str(path)).make_planner()
    assert isinstance(ahead, AnticipatingPlanner)
    assert ahead.phantom_params.behind_m == 0.0
    # the truck beside at 22 m/s of the test above: the phantoms ahead alone, 18.5 m/s
    out = ahead.plan(_beside_input(22.0))
    assert out.speed_ref_mps == pytest.approx(18.5)
    assert out.diagnostics.extra["phantom_rear_floor_mps"] is None


def test_rear_floor_full_hold_and_off_by_hand():
    """``phantoms.rear_floor``: rule 10's floor as stated, held at the ego's speed, or off."""
    oapp, full, hold = _planners(rear_floor="hold")
    off = AnticipatingPlanner(
        full.config, dataclasses.replace(full.phantom_params, rear_floor="off")
    )
    assert full.phantom_params.rear_floor == "full"  # the default
    # the truck beside the ego of the tests above, at 24 m/s: the phantoms ahead alone allow
    # 20 - 3 x 0.5 = 18.5 m/s (their bound is lower still), the phantom behind asks for
    # 24 - 4.75 * 3.5 / 5.2 = 20.80 m/s, above the ego's 20 m/s, below PF-OAPP's 21.75
    inp = _beside_input(24.0)
    a, f, h, o = oapp.plan(inp), full.plan(inp), hold.plan(inp), off.plan(inp)
    floor = 24.0 - 4.75 * 3.5 / 5.2
    assert f.diagnostics.extra["phantom_speed_bound_mps"] < 18.5
    assert 20.0 < floor < a.speed_ref_mps == pytest.approx(21.75)
    assert f.speed_ref_mps == pytest.approx(floor)  # full: faster than the ego is now
    assert h.speed_ref_mps == pytest.approx(20.0)  # hold: keeps its speed, no faster
    assert o.speed_ref_mps == pytest.approx(18.5)  # off: the phantoms ahead alone
    for out in (f, h):
        assert out.diagnostics.extra["phantom_rear_floor_mps"] == pytest.approx(floor)
    assert o.diagnostics.extra["phantom_rear_floor_mps"] is None
    assert f.diagnostics.fy == h.diagnostics.fy == o.diagnostics.fy == a.diagnostics.fy
    # a floor below the ego's speed: hold acts as full (the truck at 22 m/s: 18.80 m/s)
    slow = _beside_input(22.0)
    assert hold.plan(slow).speed_ref_mps == pytest.approx(full.plan(slow).speed_ref_mps)
    assert full.plan(slow).speed_ref_mps == pytest.approx(22.0 - 4.75 * 3.5 / 5.2)
    with pytest.raises(ValueError, match=r"PhantomParams\.rear_floor"):
        PhantomParams(rear_floor="sometimes")


def test_rear_floor_off_also_drops_the_perceived_cars_floor():
    """The slow truck (rear phantom's floor 11.80) with a car seen behind in lane 2 whose
    floor is 26 - 7.5 * 3.5 / 5.2 = 20.95 m/s (test_a_perceived_car_behind_also_raises_the_
    floor): in full that sets the reference; off leaves the phantoms ahead alone, 18.5 m/s;
    hold caps it at the ego's 20 m/s."""
    _oapp, full, off = _planners(rear_floor="off")
    hold = AnticipatingPlanner(
        full.config, dataclasses.replace(full.phantom_params, rear_floor="hold")
    )
    inp = _slow_truck_and_car_behind_input()
    f, o, h = full.plan(inp), off.plan(inp), hold.plan(inp)
    assert f.speed_ref_mps == pytest.approx(26.0 - 7.5 * 3.5 / 5.2)
    assert o.speed_ref_mps == pytest.approx(18.5)
    assert o.diagnostics.extra["phantom_rear_floor_mps"] is None
    assert h.speed_ref_mps == pytest.approx(20.0)


def test_rear_floor_sets_are_the_default_with_one_switch():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "oapp_sumo/data/controllers"
    base = resolve_planner("pf-oapp-anticipate").make_planner()
    for name, value in (("rear-hold", "hold"), ("rear-off", "off")):
        for path in (
            root / f"pf-oapp-anticipate-{name}.yaml",
            root / f"occlusion-study/pf-oapp-anticipate-{name}.yaml",
        ):
            got = resolve_planner(str(path)).make_planner()
            assert got.phantom_params == dataclasses.replace(base.phantom_params, rear_floor=value)
            assert got.config.name == f"pf-oapp-anticipate-{name}"
            # the study's sets differ from the plain ones only as the study's other sets do
            study = "occlusion-study" in str(path)
            assert got.config.rss_lateral_response is not study


# --- rules 11-12: the RSS floor approached, and the escape from a cut-in ------------------


def test_response_decel_by_hand():
    from oapp_sumo.core.phantom import response_decel

    p = rss.DEFAULT_RSS_PARAMS  # b_min 4, b_max 8 m/s^2
    # a car 27.2 m ahead at 25 m/s, the ego at 20.3: room 27.2 + 25^2/16 = 66.26 m, need
    # 20.3^2 / 132.5 = 3.11 < b_min: RSS's own response suffices
    assert response_decel(20.3, [27.2], [25.0], p) == pytest.approx(4.0)
    # beside the ego (gap 0) at 25 m/s, the ego at 21: 441 / (2 * 39.06) = 5.645 m/s^2;
    # the nearest of two leaders sets it
    assert response_decel(21.0, [0.0, 40.0], [25.0, 25.0], p) == pytest.approx(441 / 78.125)
    # a standing car at the bumper: b_max; none or a standing ego: b_min
    assert response_decel(10.0, [0.0], [0.0], p) == 8.0
    assert response_decel(10.0, [], [], p) == 4.0
    assert response_decel(0.0, [0.0], [0.0], p) == 4.0
    # a_need is exact: braking with it from 20 m/s the ego stops where the leader (3.5 m
    # ahead at 20 m/s, braking with 8) does
    a = response_decel(20.0, [3.5], [20.0], p)
    assert a == pytest.approx(400 / (2 * 28.5))
    assert 20.0**2 / (2 * a) == pytest.approx(3.5 + 20.0**2 / 16)


def _cut_in_input(ego_v: float, car: tuple[float, float, float, float]) -> PlannerInput:
    """The ego at x 0 in lane 0 at ``ego_v``; car = (x, y, vx, vy) of a car 4.5 m x 1.8 m."""
    x, y, vx, vy = car
    ob = PerceivedObstacles(
        ids=("car",),
        x_m=np.array([x]),
        y_m=np.array([y]),
        vx_mps=np.array([vx]),
        vy_mps=np.array([vy]),
        length_m=np.array([4.5]),
        width_m=np.array([1.8]),
        labels=np.array([0], np.int8),
    )
    ego = EgoState(x_m=0.0, y_m=0.0, yaw_rad=0.0, speed_mps=ego_v)
    return PlannerInput(0.0, ego, ob, RoadGeometry(), desired_speed_mps=30.0)


def test_graded_response_approaches_the_rss_floor_instead_of_jumping_to_it():
    oapp, ant, off = _planners(graded_response=False)
    assert ant.phantom_params.graded_response
    # a car cutting in from lane 1 (vy -2.5 m/s) 3.5 m ahead of the ego's bumper at 20 m/s,
    # the ego at 20: PF-OAPP's floor v_safe(3.5, 20) = 8.6 m/s, a step of 11.4 m/s that the
    # speed loop turns into braking at its limit; rule 11 brakes with a_need =
    # 400 / (2 (3.5 + 25)) = 7.02 m/s^2: v_ref = 20 - 7.02 * T (0.5 s)
    inp = _cut_in_input(20.0, (8.0, 3.5, 20.0, -2.5))
    a, b, c = oapp.plan(inp), ant.plan(inp), off.plan(inp)
    v_safe = rss.max_safe_speed(3.5, 20.0, ant.config.rss)
    assert a.speed_ref_mps == pytest.approx(v_safe) == pytest.approx(8.56, abs=0.01)
    assert c.speed_ref_mps == a.speed_ref_mps  # rule 11 off: PF-OAPP's floor
    assert b.speed_ref_mps == pytest.approx(20.0 - 400 / 57 * 0.5)
    # 25 m ahead (gap 20.5) at 25 m/s: a_need 2.26 < b_min, so RSS's proper response (b_min
    # while it violates RSS) sets the pace: 20 - 4 * 0.5, above the floor of 14.8
    far = _cut_in_input(20.0, (25.0, 3.5, 25.0, -2.5))
    a2, b2 = oapp.plan(far), ant.plan(far)
    assert a2.speed_ref_mps == pytest.approx(rss.max_safe_speed(20.5, 25.0, ant.config.rss))
    assert b2.speed_ref_mps == pytest.approx(18.0)
    assert b2.diagnostics.fy == a2.diagnostics.fy  # the path's force is PF-OAPP's


def test_graded_response_also_caps_the_fields_braking():
    oapp = resolve_planner("pf-oapp").make_planner()
    ant = resolve_planner("pf-oapp-anticipate").make_planner()
    # a car at 29 m/s cutting in (vy -2.9 m/s) just ahead of the ego at 15 m/s (gap 0.1 m),
    # pulling away: the field's Eq. 9 asks PF-OAPP for 8 m/s^2 (15 - 8 * 0.5 = 11); a_need
    # = 225 / (2 (0.1 + 29^2 / 16)) = 2.1 < b_min, so the ego brakes with b_min: 15 - 2
    inp = _cut_in_input(15.0, (4.6, 3.2, 29.0, -2.9))
    a, b = oapp.plan(inp), ant.plan(inp)
    assert a.diagnostics.accel_des_mps2 == pytest.approx(-8.0)
    assert a.speed_ref_mps == pytest.approx(11.0)
    assert b.speed_ref_mps == pytest.approx(13.0)
    # the end of a lane the ego must leave, 20 m ahead of its CoG, is a standing leader
    # 17.75 m from its bumper: a_need = 400 / 35.5 > b_max, so the ego may brake with b_max
    # (the ego at 20 m/s: 20 - 8 * 0.5 = 16, above PF-OAPP's floor v_safe(17.75, 0))
    end = dataclasses.replace(_cut_in_input(20.0, (60.0, 7.0, 20.0, 0.0)), lane_end_m=20.0)
    v_end = rss.max_safe_speed(17.75, 0.0, ant.config.rss)
    assert v_end < 16.0
    assert oapp.plan(end).speed_ref_mps == pytest.approx(v_end)
    assert ant.plan(end).speed_ref_mps == pytest.approx(16.0)
    # the same car holding its lane beside the ego is laterally safe: nothing to grade
    calm = _cut_in_input(15.0, (5.0, 3.5, 29.0, 0.0))
    assert ant.plan(calm).speed_ref_mps == oapp.plan(calm).speed_ref_mps


def test_escape_floor_and_limits_by_hand():
    from oapp_sumo.core.phantom import cut_in_mask, escape_floor, escape_speed_limit

    p = rss.DEFAULT_RSS_PARAMS
    # a car front 10.5 m behind the ego's rear bumper, side gap 5.2 m, at 30 m/s moving
    # towards it at 2.6 m/s: t = 2 s; room 10.5 - 1 = 9.5 m; closing speed allowed
    # 4 (sqrt(4 + 4.75) - 2) = 3.83 m/s: the ego must drive at least 26.17 m/s
    v = escape_floor([-12.75], [5.2], [30.0], [2.6], -2.25, 1.0, p)
    assert v == pytest.approx(30.0 - 4.0 * (math.sqrt(4.0 + 2.0 * 9.5 / 4.0) - 2.0))
    u = 30.0 - v  # it then stops 1 m behind the ego, braking with b_min from the ego's side
    assert 9.5 - u * 2.0 == pytest.approx(u * u / 8.0)
    # beside the ego with a side gap of 0.5 m at 1 m/s (t 0.5 s), front 2 m past the rear
    # bumper: room -3 m, 0.25 - 1.5 < 0: it cannot land behind
    assert escape_floor([-0.25], [0.5], [25.0], [1.0], -2.25, 1.0, p) == math.inf
    assert escape_floor([], [], [], [], -2.25, 1.0, p) is None
    # the limit ahead: braking with 8 after 0.5 s the ego stops behind a leader 65 m ahead
    # at 25 m/s braking with 8: 8 (sqrt(0.25 + (130 + 78.125) / 8) - 0.5) = 36.95 m/s
    lim = escape_speed_limit(65.0, 25.0, 0.5, p)
    assert lim == pytest.approx(8.0 * (math.sqrt(0.25 + (130.0 + 625.0 / 8.0) / 8.0) - 0.5))
    assert lim * 0.5 + lim**2 / 16.0 == pytest.approx(65.0 + 625.0 / 16.0)
    # which cars cut in: within 50 m behind the rear bumper (-2.25) and not ahead of the
    # front (2.25), within two lanes, moving towards the ego faster than 0.2 m/s, and not a
    # follower (behind the rear bumper with no side gap)
    fronts = np.array([-12.75, -12.75, -60.0, 3.0, -5.0, -5.0, 0.0, -12.75])
    gaps = np.array([5.2, 5.2, 5.2, 5.2, -0.1, 0.3, -0.1, 5.2])
    lanes = np.array([2, 2, 2, 2, 0, 0, 1, 3])
    towards = np.array([2.6, 0.1, 2.6, 2.6, 1.0, 1.0, 1.0, 2.6])
    got = cut_in_mask(fronts, gaps, lanes, towards, 2.25, -2.25, 0, PARAMS, 0.2)
    assert got.tolist() == [True, False, False, False, False, True, True, False]
    off = PhantomParams(behind_m=0.0)
    assert not cut_in_mask(fronts, gaps, lanes, towards, 2.25, -2.25, 0, off, 0.2).any()


def test_the_ego_escapes_forward_from_a_car_cutting_in_from_behind():
    oapp, ant, off = _planners(escape_cut_ins=False)
    assert ant.phantom_params.escape_cut_ins

    def cut_in(car: tuple[float, float, float, float], lead: bool) -> PlannerInput:
        inp = _cut_in_input(20.0, car)
        if not lead:
            return inp
        ob = inp.obstacles  # a leader 60 m ahead in the ego's lane at 20 m/s
        both = PerceivedObstacles(
            ids=("car", "lead"),
            x_m=np.append(ob.x_m, 60.0),
            y_m=np.append(ob.y_m, 0.0),
            vx_mps=np.append(ob.vx_mps, 20.0),
            vy_mps=np.append(ob.vy_mps, 0.0),
            length_m=np.append(ob.length_m, 4.5),
            width_m=np.append(ob.width_m, 1.8),
            labels=np.append(ob.labels, np.int8(0)),
        )
        return dataclasses.replace(inp, obstacles=both)

    # The ego at 20 m/s; a car in lane 2 (side gap 5.2 m) at 24 m/s, its front 4.5 m behind
    # the ego's rear bumper, moving in at 2.6 m/s (t = 2 s): v_esc = 24 - 4 (sqrt(4 + 2 *
    # 3.5 / 4) - 2) = 22.41 m/s. The leader: the ego violates RSS with it (d_lon 65.8 m >
    # 55.5), so PF-OAPP brakes with b_min, 20 - 4 * 0.5 (its floor v_safe(55.5, 20) is
    # 18.46). Rule 12 raises the reference by at most the acceleration limit per step, to
    # 21.75, well below the limit 8 (sqrt(0.25 + (111 + 50) / 8) - 0.5) = 32.0 m/s from
    # which it still stops behind the leader. The answers are judged at the car's earliest
    # arrival, at 3.5 m/s: t_min = 5.2 / 3.5 = 1.486 s (t_min^2 = 2.207; at 3.5 m/s v_esc
    # would be 21.99, less than 22.41). Escaping, the car's front is then 4.5 - 4 * 1.486 +
    # 1.75 * 2.207 = 2.42 m behind the ego's rear, or more if it brakes; letting it pass
    # (the ego braking with b_min) its front would be -4.5 + 4 * 1.486 + 2 * 2.207 = 5.86 m
    # past the ego's rear bumper, or 5.86 - 4 * 2.207 = -2.97 braking with 8: a range
    # through fully alongside (-4.5): escaping leaves more room
    car = (-9.0, 7.0, 24.0, -2.6)
    a, b, c = (pl.plan(cut_in(car, True)) for pl in (oapp, ant, off))
    v_safe = rss.max_safe_speed(55.5, 20.0, ant.config.rss)
    assert v_safe == pytest.approx(18.46, abs=0.01)
    assert a.speed_ref_mps == pytest.approx(18.0)
    assert b.speed_ref_mps == pytest.approx(21.75)
    assert b.diagnostics.extra["escape_speed_mps"] == pytest.approx(21.75)
    assert c.speed_ref_mps == pytest.approx(a.speed_ref_mps)  # rule 12 off
    assert b.diagnostics.fy == a.diagnostics.fy
    # the same car holding its lane: nothing cuts in, PF-OAPP's reference
    d = ant.plan(cut_in((-9.0, 7.0, 24.0, 0.0), True))
    assert d.speed_ref_mps == pytest.approx(a.speed_ref_mps)
    assert d.diagnostics.extra["escape_speed_mps"] is None
    # A car at 30 m/s, front 10.5 m behind (v_esc 26.17, the test above), with nothing
    # ahead: PF-OAPP accelerates to 21.75. Escaping (3.5 m/s^2), the car's front is -10.5 +
    # 10 * 1.486 - 3.86 = 0.49 m past the ego's rear at t_min if it keeps its speed (the
    # boxes overlap by 0.49 m); letting it pass (the ego braking with b_min), p = -10.5 +
    # 14.86 + 4.41 = 8.77 m if it keeps its speed but, braking with up to b_max, down to
    # -0.06, through fully alongside (-4.5): neither is safe under both reactions, letting
    # it pass is not the better, the ego escapes: 21.75
    fast = (-15.0, 7.0, 30.0, -2.6)
    a2, b2 = oapp.plan(cut_in(fast, False)), ant.plan(cut_in(fast, False))
    assert a2.speed_ref_mps == pytest.approx(21.75)
    assert b2.speed_ref_mps == pytest.approx(21.75)
    assert b2.diagnostics.extra["escape_speed_mps"] == pytest.approx(21.75)
    # At 35 m/s, front 12 m behind: escaping, p = -12 + 15 * 1.486 - 3.86 = 6.42 if it
    # keeps its speed, 6.42 - 8.83 = -2.41 braking with 8, a range through 4.5 (alongside:
    # -4.5); letting it pass, p = -12 + 22.29 + 4.41 = 14.70 or 14.70 - 8.83 = 5.87, past
    # 4.5 (the boxes overlap by at most 9 - 5.87 = 3.13 m): the ego lets it pass, braking
    # with b_min: 20 - 4 * 0.5
    faster = (-16.5, 7.0, 35.0, -2.6)
    b3 = ant.plan(cut_in(faster, False))
    assert b3.speed_ref_mps == pytest.approx(18.0)
    assert b3.diagnostics.extra["escape_speed_mps"] == pytest.approx(18.0)


def test_cut_in_clearance_by_hand():
    from oapp_sumo.core.phantom import cut_in_clearance

    # the two cars of the test above, the ego's rear bumper at -2.25, both 4.5 m long
    args = ([-6.75, -12.75], [4.5, 4.5], [5.2, 5.2], [24.0, 30.0], [2.6, 2.6], -2.25, 4.5, 20.0)
    # ahead of the ego's rear by p = front - rear + dv t - a t^2 / 2 at t = 2 s, the cars
    # keeping their speed: accelerating with 3.5: p = -4.5 + 8 - 7 = -3.5 (clear 3.5) and
    # -10.5 + 20 - 7 = 2.5 (overlap: max(-2.5, 2.5 - 9) = -2.5): the least is -2.5
    assert cut_in_clearance(*args, 3.5) == pytest.approx(-2.5)
    # braking with 4: p = 11.5 (clear 2.5) and 17.5 (clear 8.5): the least is 2.5
    assert cut_in_clearance(*args, -4.0) == pytest.approx(2.5)
    # the cars braking with up to 4 as well: p in [3.5, 11.5] passes 4.5 (fully alongside,
    # -4.5) and p in [9.5, 17.5] (clear at least 0.5): the least is -4.5
    assert cut_in_clearance(*args, -4.0, 4.0) == pytest.approx(-4.5)
    # escaping with 3.5 while they may brake with up to 8: p in [-19.5, -3.5] (clear 3.5)
    # and [-13.5, 2.5] (the worst end overlaps by 2.5): braking only helps an escape
    assert cut_in_clearance(*args, 3.5, 8.0) == pytest.approx(-2.5)
    # both stop rather than reverse (t = 1 / 0.5 = 2 s): the ego at 2 m/s braking with 4
    # stops after 0.5 m (not 2 * 2 - 8 = -4 m); a car 15.5 m behind its rear bumper at
    # 3 m/s stops after 9 / 16 m braking with 8 (p = -15.5 + 0.5625 - 0.5) and drives 6 m
    # keeping its speed (p = -15.5 + 6 - 0.5 = -10): the least clearance is 10 m
    one = ([-17.75], [4.5], [1.0], [3.0], [0.5], -2.25, 4.5, 2.0)
    assert cut_in_clearance(*one, -4.0, 8.0) == pytest.approx(10.0)
    assert cut_in_clearance(*one, -4.0, 0.0) == pytest.approx(10.0)
    assert cut_in_clearance([], [], [], [], [], -2.25, 4.5, 20.0, 0.0) == math.inf


def test_a_car_starting_its_cut_in_is_judged_at_the_fastest_lateral_speed():
    from oapp_sumo.core.phantom import cut_in_clearance

    ant = resolve_planner("pf-oapp-anticipate").make_planner()
    assert ant.phantom_params.lateral_speed_mps == 3.5
    # k15 s005 in miniature: the ego at 20 m/s (rear bumper -2.25, nothing ahead: PF-OAPP
    # accelerates to 21.75); a car 16 m/s faster in lane 2 (side gap 5.2 m), its front 21 m
    # behind the ego's rear bumper, starting its change at a measured 1.3 m/s (t = 4 s).
    car = (-25.5, 7.0, 36.0, -1.3)
    args = ([-23.25], [4.5], [5.2], [36.0], [1.3], -2.25, 4.5, 20.0)
    # At t = 4 s: letting it pass (the ego braking with 4 drives 48 m; the car 144 m, or 80
    # braking with 8) p in [-21 + 80 - 48, -21 + 144 - 48] = [11, 75], its rear at least 2 m
    # ahead of the ego's front; escaping (3.5 m/s^2: 108 m) p in [-49, 15] passes 4.5 (fully
    # alongside): judged so, the ego would let it pass, braking with b_min
    assert cut_in_clearance(*args, -4.0, 8.0) == pytest.approx(2.0)
    assert cut_in_clearance(*args, 3.5, 8.0) == pytest.approx(-4.5)
    # The same car at 3.5 m/s (t = 5.2 / 3.5 = 1.486 s, where it was 2.2-2.8 m/s steps
    # later): escaping (the ego drives 29.71 + 3.86 m, the car 53.49, or 8.83 less braking)
    # p in [-9.92, -1.09], it lands at least 1.09 m behind whatever it does; letting it pass
    # (the ego drives 25.30 m) p in [-1.64, 7.19] passes 4.5: fully alongside
    fast = (*args[:4], [3.5], *args[5:])
    t = 5.2 / 3.5
    p_hi = -21.0 + 36.0 * t - (20.0 * t + 1.75 * t * t)
    assert -p_hi == pytest.approx(1.09, abs=0.01)
    assert cut_in_clearance(*fast, 3.5, 8.0) == pytest.approx(-p_hi)
    assert cut_in_clearance(*fast, -4.0, 8.0) == pytest.approx(-4.5)
    # rule 12 judges the arrival at max(measured, phantoms.lateral_speed_mps): it escapes
    out = ant.plan(_cut_in_input(20.0, car))
    assert out.speed_ref_mps == pytest.approx(21.75)
    assert out.diagnostics.extra["escape_speed_mps"] == pytest.approx(21.75)
