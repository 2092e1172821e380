"""The study's forced lane changes (oapp_sumo.studies.density.traffic.ForcedLaneChanges):
the clear-target test computed for the candidate movers only is the all-pairs test masked
to them, on random traffic."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from oapp_sumo.studies.density.traffic import ForcedLaneChanges, LaneChangeConfig


def _all_pairs(cfg, s, lane, length_m, r, n_lanes, movers):
    """The test as it was: every pair of vehicles, then masked to the movers."""
    n = len(s)
    gap = np.abs(s[:, None] - s[None, :]) - 0.5 * (length_m[:, None] + length_m[None, :])
    near = gap < cfg.clearance_m
    np.fill_diagonal(near, False)
    blocked = np.zeros((n, n_lanes), bool)
    for ln in range(n_lanes):
        blocked[:, ln] = np.any(near & (lane[None, :] == ln), axis=1)
    ego_gap = np.abs(s - r.s_m) - 0.5 * (length_m + r.ego_box[2])
    blocked[:, r.lane_index] |= ego_gap < cfg.clearance_m
    clear = np.zeros((n, n_lanes), bool)
    rows = np.arange(n)
    for step in (-2, 2):
        target = lane + step
        ok = (target >= 0) & (target < n_lanes)
        mid = np.minimum(np.maximum(lane + step // 2, 0), n_lanes - 1)
        tgt = np.minimum(np.maximum(target, 0), n_lanes - 1)
        ok &= ~blocked[rows, mid] & ~blocked[rows, tgt]
        clear[rows[ok], tgt[ok]] = True
    return clear & movers[:, None]


def test_clear_targets_of_the_movers_are_the_all_pairs_test():
    rng = np.random.default_rng(4)
    cfg = LaneChangeConfig()
    actor = ForcedLaneChanges(cfg=cfg, seed=1, step_s=0.1)
    hits = 0
    for _ in range(300):
        n = int(rng.integers(1, 120))
        n_lanes = int(rng.integers(3, 6))
        s = rng.uniform(0.0, rng.choice([100.0, 2000.0]), n)
        lane = rng.integers(0, n_lanes, n)
        length_m = rng.choice([4.5, 5.0, 12.0], n)
        r = SimpleNamespace(
            s_m=float(rng.uniform(0.0, 2000.0)),
            ego_box=np.array([0, 0, 4.5, 1.8, 0]),
            lane_index=int(rng.integers(n_lanes)),
        )
        movers = rng.random(n) < rng.choice([0.0, 0.2, 1.0])
        got = actor._clear_targets(s, lane, length_m, r, n_lanes, np.flatnonzero(movers))
        want = _all_pairs(cfg, s, lane, length_m, r, n_lanes, movers)
        np.testing.assert_array_equal(got, want)
        hits += int(want.any())
    assert hits > 50  # most draws have a clear target somewhere
