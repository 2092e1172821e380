"""Tests of the ego's collision monitor (oapp_sumo.sim.callbacks.CollisionMonitor) on
hand-made step records: our box check finds overlaps SUMO does not report."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from oapp_sumo.core import dynamics, rss
from oapp_sumo.sim.callbacks import CollisionMonitor
from oapp_sumo.sim.sumo_adapter import Collision, VehicleBatch


def record(t: float, xs: list[float], ids: tuple[str, ...] = ("a", "b", "c")):
    """The ego at the origin heading +x (a 4.5 x 1.8 m box); cars of the same size at x = xs
    on the ego's line (y = 0), standing."""
    n = len(ids)
    around = VehicleBatch(
        ids=ids,
        x_m=np.array(xs, float),
        y_m=np.zeros(n),
        yaw_rad=np.zeros(n),
        speed_mps=np.zeros(n),
        lat_speed_mps=np.zeros(n),
        length_m=np.full(n, 4.5),
        width_m=np.full(n, 1.8),
    )
    safe = np.zeros(n, bool)
    return SimpleNamespace(
        time_s=t,
        ego=dynamics.BicycleState(0.0, 0.0, 0.0, 10.0, 0.0, 0.0),
        ego_box=np.array([0.0, 0.0, 4.5, 1.8, 0.0]),
        yaw_rel_rad=0.0,
        s_m=0.0,
        d_m=0.0,
        around=around,
        around_s_m=np.array(xs, float),
        around_d_m=np.zeros(n),
        around_rel_v_mps=np.zeros((n, 2)),
        around_rss=rss.RSSState(np.ones(n), np.ones(n), np.ones(n), np.ones(n), safe, safe, safe),
    )


def test_box_overlaps_start_one_collision_each_and_sumo_adds_its_own():
    m = CollisionMonitor("ego")
    m.update(record(0.0, [30.0, -30.0, 60.0]), [])
    assert m.events == []
    m.update(record(0.1, [4.0, -30.0, 60.0]), [])  # a touches the ego's front
    m.update(record(0.2, [4.0, -4.4, 60.0]), [])  # a still (no new event), b from behind
    m.update(record(0.3, [30.0, -4.4, 60.0]), [Collision("c", "ego", "collision")])
    m.update(record(0.4, [4.0, -30.0, 60.0]), [])  # a again: a new onset
    got = [(e["time_s"], e["other"], e["box_overlap"], e["sumo_types"]) for e in m.events]
    assert got == [
        (0.1, "a", True, []),
        (0.2, "b", True, []),
        (0.3, "c", False, ["collision"]),
        (0.4, "a", True, []),
    ]
    m.update(record(0.5, [], ids=()), [])  # nobody around
    assert len(m.events) == 4


def test_vehicle_boxes_are_built_once_and_read_only():
    around = record(0.0, [30.0, -30.0, 60.0]).around
    b = around.boxes()
    assert b is around.boxes() and not b.flags.writeable
    want = np.column_stack(
        [[30.0, -30.0, 60.0], np.zeros(3), np.full(3, 4.5), np.full(3, 1.8), np.zeros(3)]
    )
    np.testing.assert_array_equal(b, want)
