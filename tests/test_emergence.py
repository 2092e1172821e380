"""Tests of the emergence analysis (oapp_sumo.sim.emergence) on hand-made step records."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from oapp_sumo.core import dynamics, rss
from oapp_sumo.core.perception import Label
from oapp_sumo.sim.emergence import (
    CLOSING_FLOOR_MPS,
    EmergenceAnalysis,
    ahead_of_ego,
    time_to_react_s,
)

DT = 0.5


def record(t, labels, emerged=(), *, vx=20.0, vy=0.0, yaw_rate=0.0, d=0.0, gap=30.0):
    """One record with the ego at s = 0 and one car "c" 35 m ahead, 3.5 m to the left."""
    n = 1
    flags = np.array([True])
    return SimpleNamespace(
        time_s=t,
        ego=dynamics.BicycleState(0.0, d, 0.0, vx, vy, yaw_rate),
        perception=SimpleNamespace(
            ids=("c",), labels=np.array([labels], np.int8), emerged_now=tuple(emerged)
        ),
        s_m=0.0,
        d_m=d,
        around_s_m=np.full(n, 35.0),
        around_d_m=np.full(n, 3.5 + d),
        around_rel_v_mps=np.array([[-2.0, -0.5]]),
        around_rss=rss.RSSState(
            np.array([gap]), np.array([1.7]), np.ones(n), np.ones(n), flags, ~flags, ~flags
        ),
        around_closing=flags,
    )


def test_offsets_of_a_car_behind_to_the_right():
    """lon_offset_m and lat_offset_m are the car's centre minus the ego's (s along, d left)."""
    a = EmergenceAnalysis()
    a.on_step(record(0.0, Label.OCCLUDED))
    r = record(0.5, Label.EMERGED, ["c"], d=0.2)
    r.s_m, r.around_s_m, r.around_d_m = 100.0, np.array([60.0]), np.array([-3.3])
    a.on_step(r)
    (ev,) = a.values()
    assert ev["lon_offset_m"] == pytest.approx(-40.0) and ev["lat_offset_m"] == pytest.approx(-3.5)
    assert ev["center_distance_m"] == pytest.approx(np.hypot(40.0, 3.5))
    assert not ahead_of_ego(ev)


def test_event_at_emergence_and_the_response_window():
    a = EmergenceAnalysis(window_s=1.0)
    a.on_step(record(0.0, Label.VISIBLE))
    a.on_step(record(0.5, Label.OCCLUDED))
    a.on_step(record(1.0, Label.OCCLUDED))
    a.on_step(record(1.5, Label.EMERGED, ["c"], d=0.0))
    a.on_step(record(2.0, Label.EMERGED, vx=19.0, yaw_rate=0.1, d=-0.4))  # brakes, turns
    a.on_step(record(2.5, Label.EMERGED, vx=18.0, yaw_rate=0.1, d=-0.6))
    a.on_step(record(3.0, Label.EMERGED, vx=10.0, d=-2.0))  # beyond the window
    (ev,) = a.values()
    assert ev["vehicle"] == "c" and ev["time_s"] == 1.5
    assert ev["hidden_s"] == pytest.approx(1.0)  # occluded from 0.5 on
    assert ev["gap_m"] == 30.0 and ev["lateral_gap_m"] == 1.7
    assert ev["center_distance_m"] == pytest.approx(np.hypot(35.0, 3.5))
    assert (ev["lon_offset_m"], ev["lat_offset_m"]) == (35.0, 3.5)  # ahead, to the left
    assert ahead_of_ego(ev) and not ahead_of_ego({**ev, "lon_offset_m": -1.0})
    assert ahead_of_ego({**ev, "lon_offset_m": 0.0})  # level: the RSS check's front car
    assert not ahead_of_ego({"gap_m": 1.0})  # an event of an older run
    assert (ev["rel_lon_mps"], ev["rel_lat_mps"]) == (-2.0, -0.5)
    assert ev["rss_lon_unsafe"] and not ev["rss_lat_unsafe"] and not ev["rss_violation"]
    assert ev["time_to_react_s"] == pytest.approx(max(30.0 / 2.0, 1.7 / 0.5))
    assert ev["response_s"] == pytest.approx(1.0)
    # 2.0: dvx/dt = -2, vx r = 19.5 * 0.05; 2.5: dvx/dt = -2, vx r = 18.5 * 0.1
    assert ev["peak_decel_mps2"] == pytest.approx(2.0)
    assert ev["peak_lat_accel_mps2"] == pytest.approx(18.5 * 0.1)
    assert ev["max_lat_dev_m"] == pytest.approx(0.6)
    assert a.result() == a.values()


def test_time_to_react():
    assert time_to_react_s(30.0, 0.0, 3.0, 0.0) == pytest.approx(10.0)
    assert time_to_react_s(0.0, 2.0, 0.0, 0.5) == pytest.approx(4.0)
    assert time_to_react_s(30.0, 2.0, 3.0, 1.0) == pytest.approx(10.0)
    assert time_to_react_s(30.0, 2.0, 3.0, 0.0) is None  # side gap open, not closing
    assert time_to_react_s(30.0, 0.0, -1.0, 0.0) is None
    assert time_to_react_s(0.0, 0.0, 0.0, 0.0) == 0.0


def test_time_to_react_is_none_below_the_closing_floor():
    """A gap closing at less than CLOSING_FLOOR_MPS = 0.1 m/s gives None, not 20 404 s."""
    assert CLOSING_FLOOR_MPS == 0.1
    assert time_to_react_s(20.404, 0.0, 0.001, 0.0) is None  # would be 20 404 s
    assert time_to_react_s(30.0, 0.0, 0.099, 0.0) is None
    assert time_to_react_s(30.0, 0.0, 0.1, 0.0) == pytest.approx(300.0)  # at the floor
    assert time_to_react_s(0.0, 1.7, 0.0, 0.05) is None  # side gap open, too slow
    assert time_to_react_s(0.0, 1.7, 0.0, 0.5) == pytest.approx(3.4)
