"""Tests of the pure helpers of one ego step (oapp_sumo.sim.step), without SUMO."""

from __future__ import annotations

import numpy as np

from oapp_sumo.sim.step import CLOSING_LAT_MPS, CLOSING_LON_MPS, closing_mask, closing_speeds


def test_closing_speeds_signs():
    # ahead and slower; behind and faster; left moving right; right moving right
    ds = np.array([20.0, -20.0, 0.0, 0.0])
    dd = np.array([0.0, 0.0, 3.5, -3.5])
    rel_vs = np.array([-2.0, 2.0, 0.0, 0.0])
    rel_vd = np.array([0.0, 0.0, -0.5, -0.5])
    lon, lat = closing_speeds(ds, dd, rel_vs, rel_vd)
    assert lon.tolist() == [2.0, 2.0, 0.0, 0.0]
    assert lat.tolist() == [0.0, 0.0, 0.5, -0.5]


def test_closing_mask():
    ds = np.array([20.0, 20.0, 20.0, 2.0, 20.0])
    dd = np.array([3.5, 3.5, 3.5, 3.5, 3.5])
    rel_vs = np.array([0.0, -1.0, 1.0, -1.0, -0.5 * CLOSING_LON_MPS])
    rel_vd = np.array([-1.0, 0.0, 0.0, 0.0, -0.5 * CLOSING_LAT_MPS])
    gap_x = np.array([15.0, 15.0, 15.0, 0.0, 15.0])
    got = closing_mask(ds, dd, rel_vs, rel_vd, gap_x)
    # moves towards the ego; gap shrinks; gap grows; beside (no gap to shrink); too slow
    assert got.tolist() == [True, True, False, False, False]
    assert closing_mask(*(np.zeros(0),) * 5).shape == (0,)
