"""Phantom vehicles in the blind area (oapp_sumo.core.phantom) and pf-oapp-anticipate.

The numbers are derived by hand in the comments: sensor at the origin, lanes of 3.5 m with
centres 0, 3.5, 7 (lane 0 the ego's), a truck 12 m x 2.5 m centred at (30, 3.5), phantoms
4.5 m x 1.8 m.
"""

from __future__ import annotations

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
from oapp_sumo.planning.planner import EgoState, PerceivedObstacles, PlannerInput

LANES = np.array([0.0, 3.5, 7.0])
PARAMS = PhantomParams(clearance_m=1.0)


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
    import dataclasses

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
