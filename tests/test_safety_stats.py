"""The safety figures of a study (oapp_sumo.studies.density.safety): exact bounds, sums."""

from __future__ import annotations

import json
import math

import pytest

from oapp_sumo.studies.density.safety import (
    clopper_pearson_upper,
    runs_needed,
    safety_figures,
    safety_markdown,
)


def test_upper_bound_with_no_event_is_the_closed_form() -> None:
    # P(X = 0 | n, p) = (1 - p)^n = 0.025  <=>  p = 1 - 0.025^(1/n)
    for n in (1, 10, 200, 245):
        assert clopper_pearson_upper(0, n) == pytest.approx(1 - 0.025 ** (1 / n), rel=1e-12)
    assert clopper_pearson_upper(0, 200) == pytest.approx(0.018275, abs=1e-6)


def test_upper_bound_solves_the_binomial_tail() -> None:
    from scipy.stats import binom

    for k, n in ((1, 10), (3, 200), (7, 50)):
        p = clopper_pearson_upper(k, n)
        assert binom.cdf(k, n, p) == pytest.approx(0.025, rel=1e-9)
    # the textbook value: 1 of 10 -> [0.0025, 0.4450]
    assert clopper_pearson_upper(1, 10) == pytest.approx(0.4450, abs=1e-4)


def test_upper_bound_edges() -> None:
    assert clopper_pearson_upper(5, 5) == 1.0
    assert math.isnan(clopper_pearson_upper(0, 0))
    with pytest.raises(ValueError):
        clopper_pearson_upper(3, 2)
    with pytest.raises(ValueError):
        clopper_pearson_upper(0, 5, confidence=1.0)


def test_runs_needed_for_a_bound() -> None:
    # 1 - 0.025^(1/244) = 1.5004 % > 1.5 %, 1 - 0.025^(1/245) = 1.4944 %
    assert runs_needed(0.015) == 245
    assert clopper_pearson_upper(0, 245) <= 0.015 < clopper_pearson_upper(0, 244)


def _row(planner: str, k: float, **values: object) -> dict[str, object]:
    base = {
        "planner": planner,
        "density_veh_per_km_lane": k,
        "status": "ok",
        "measured_s": 1800.0,
        "distance_km": 10.0,
        "collisions": 0,
        "collisions_at_fault": 0,
        "collision_blame": "{}",
        "rss_violation_s": 0.0,
        "rss_violation_ahead_s": 0.0,
        "min_ttc_s": None,
        "unplanned_lane_departures": 0,
        "cut_ins": 0,
        "emergence_events": 0,
    }
    return {**base, **values}


def test_figures_sum_the_runs_of_each_planner() -> None:
    rows = [
        _row(
            "a",
            10,
            collisions=2,
            collisions_at_fault=1,
            collision_blame=json.dumps({"ego_rear_ended": 1, "side_swiped_by_other": 1}),
            rss_violation_s=90.0,
            rss_violation_ahead_s=30.0,
            min_ttc_s=0.0,
            unplanned_lane_departures=2,
        ),
        _row(
            "a",
            20,
            collisions=1,
            collision_blame=json.dumps({"side_swiped_by_other": 1}),
            rss_violation_s=90.0,
            rss_violation_ahead_s=0.0,
            min_ttc_s=4.0,
        ),
        _row("a", 20, status="error", collisions=None),
        _row("b", 10, min_ttc_s=2.0, cut_ins=3),
    ]
    a, b = safety_figures(rows)
    assert (a.planner, a.runs, a.failed, a.hours) == ("a", 2, 1, 1.0)
    assert (a.runs_with_collision, a.collisions, a.runs_at_fault, a.collisions_at_fault) == (
        2,
        3,
        1,
        1,
    )
    assert a.blame == {"ego_rear_ended": 1, "side_swiped_by_other": 2}
    assert a.per_hour(a.rss_violation_s) == 180.0  # 180 s in 1 h
    assert a.per_hour(a.rss_violation_ahead_s) == 30.0
    assert a.min_ttc_s == [0.0, 4.0] and a.no_conflict_runs == 0
    assert a.ttc_quantiles()[3] == 2.0  # the median of 0 and 4
    assert (a.lane_departures, a.runs_with_lane_departure) == (2, 1)
    assert a.by_density == {10.0: (1, 1, 1), 20.0: (1, 1, 0)}
    assert (b.runs, b.runs_with_collision, b.cut_ins, b.min_ttc_s) == (1, 0, 3, [2.0])
    text = safety_markdown([a, b], "t", None)
    assert "| a | 2 | 1.00 | 20.0 | 2/2 (100.0 %, ≤ 100.00 %) |" in text
    assert f"0/1 (0.0 %, ≤ {100 * (1 - 0.025):.2f} %)" in text
