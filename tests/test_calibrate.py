"""The calibration of the paper set's free parameters (oapp_sumo.studies.paper.calibrate):
its parameter files, score and search, and the sensitivity figure. The calibration's real
runs are ``oapp-sumo reproduce --calibrate`` (docs/reproduction.md); what the chosen values
achieve on held-out variants is asserted on real runs in tests/test_reproduce.py."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from oapp_sumo.config.parameter_sets import load_parameter_set
from oapp_sumo.studies.paper.calibrate import (
    FREE,
    ROUNDS,
    WEIGHTS,
    coordinate_search,
    paper_values,
    run_properties,
    run_score,
    write_parameter_sets,
)
from oapp_sumo.studies.paper.reproduce import CLAIMS
from oapp_sumo.viz.sensitivity import sensitivity_figure


def test_paper_values_are_the_packaged_sets() -> None:
    got = paper_values()
    pset = load_parameter_set(
        Path(__file__).parents[1] / "oapp_sumo/data/controllers/paper/pf-oapp.yaml"
    )
    assert got["field.obstacle_amplitude"] == pset.planner_config.field.obstacle_amplitude
    assert got["speed.virtual_mass"] == pset.planner_config.speed.virtual_mass
    assert got["perception.emerged_clear_after_s"] == pset.perception.emerged_clear_after_s
    assert set(got) == {p.path for p in FREE}


def test_written_sets_override_only_the_given_keys_for_all_three(tmp_path: Path) -> None:
    files = write_parameter_sets(
        tmp_path,
        {
            "field.obstacle_amplitude": 7.5,
            "controller.lqr_q_heading_rate_s2prad2": 2.0,
            "perception.hidden_until_detected": True,
        },
    )
    paper = {p: load_parameter_set(f) for p, f in files.items()}
    for name, s in paper.items():
        assert s.planner_config.field.obstacle_amplitude == 7.5, name
        assert s.controller.lqr_q_heading_rate_s2prad2 == 2.0, name
        assert s.perception.hidden_until_detected is True, name
        # everything else as in the paper set
        assert s.planner_config.field.divider_amplitude == paper_values()["field.divider_amplitude"]
    assert paper["pf-sp"].planner_config.occlusion_aware is False
    assert paper["pf-cs"].planner_config.speed_mode == "constant"
    assert paper["pf-oapp"].planner_config.occlusion_aware is True


GOOD = {
    "max_lateral_deviation_m": 0.1,
    "max_abs_yaw_deg": 0.2,
    "max_abs_sideslip_deg": 0.1,
    "max_abs_steer_deg": 0.5,
    "collisions": 0,
    "end_reason": "end_time",
    "steer_saturated_s": 0.0,
    "min_speed_mps": 24.0,
}


@pytest.mark.parametrize(
    ("change", "accel", "lost"),
    [
        ({}, -3.0, None),
        ({"max_lateral_deviation_m": 0.6}, -3.0, "in_lane"),
        ({"max_abs_yaw_deg": 0.6}, -3.0, "smooth"),
        ({"collisions": 1}, -3.0, "no_collision"),
        ({}, -8.0, "brake_ok"),
        ({"min_speed_mps": 14.0}, -3.0, "plausible"),
        ({"end_reason": "left_road"}, -3.0, "plausible"),
        ({"left_road_at_s": 12.3}, -3.0, "plausible"),
    ],
)
def test_run_properties_and_score(change: dict, accel: float, lost: str | None) -> None:
    props = run_properties({**GOOD, **change}, accel, 8.0, 30.0)
    assert {k for k, ok in props.items() if not ok} == ({lost} if lost else set())
    assert run_score(props) == pytest.approx(
        1.0 - (WEIGHTS[lost] / sum(WEIGHTS.values()) if lost else 0.0)
    )


class _Quadratic:
    """A stand-in for the runs: the score peaks at known values (tests the search alone)."""

    def __init__(self, best: dict[str, float]) -> None:
        self.best = best
        self.calls = 0

    def score(self, values: dict[str, float]) -> dict[str, Any]:
        self.calls += 1
        d = sum(np.log(values[k] / self.best[k]) ** 2 for k in self.best)
        return {"values": dict(values), "score": -float(d), "shares": {}}


def test_coordinate_search_moves_towards_a_better_score_and_logs_every_step() -> None:
    start = paper_values()
    best = dict(start)
    best["field.obstacle_amplitude"] = start["field.obstacle_amplitude"] * 0.5
    best["speed.virtual_mass"] = start["speed.virtual_mass"] * 2.0
    ev = _Quadratic(best)
    log: list[dict[str, Any]] = []
    got = coordinate_search(ev, start, log)  # type: ignore[arg-type]
    assert got["field.obstacle_amplitude"] == pytest.approx(
        best["field.obstacle_amplitude"], rel=0.01
    )
    assert got["speed.virtual_mass"] == pytest.approx(best["speed.virtual_mass"], rel=0.01)
    assert got["field.divider_amplitude"] == start["field.divider_amplitude"]
    assert len(log) == 1 + sum(len(r) for r in ROUNDS) * len(FREE)


def test_sensitivity_figure_is_drawn(tmp_path: Path) -> None:
    from PIL import Image

    rows = []
    for p in FREE[:3]:
        for f in (0.5, 1.0, 2.0):
            rows.append(
                {"parameter": p.path, "factor": f, "value": f}
                | {c.key: min(1.0, f / 2) for c in CLAIMS}
            )
    path = sensitivity_figure(
        rows, tmp_path / "s.png", ["t00", "t01"], {c.key: c.text for c in CLAIMS}
    )
    with Image.open(path) as im:
        assert im.format == "PNG" and im.size[0] >= 600
        assert np.asarray(im.convert("L"), dtype=float).std() > 5.0


def test_documented_consequences_follow_from_the_paper_set() -> None:
    """docs/equations.md's force and braking figures are those of the current paper set."""
    import math

    v = paper_values()
    a_ob, a_ld, m_v = (
        v["field.obstacle_amplitude"],
        v["field.divider_amplitude"],
        v["speed.virtual_mass"],
    )
    k = math.log(1 / 0.05)
    peak = a_ob * math.sqrt(2 * k) * math.exp(-0.5) / 0.95
    divider = a_ld * math.exp(-0.5) / 0.5833
    text = (Path(__file__).parents[1] / "docs" / "equations.md").read_text()
    for s in (
        f"for the paper set's $A_{{OB}}$ = {a_ob:g} and $A_{{LD}}$ = {a_ld:g}",
        f"boundary force {2 * k * a_ob * 0.05 / (0.95 * 2.15):.2f} fu/m (for $a_y$ = 2.15 m)",
        f"about ${peak:.1f}/a$ fu/m",
        f"the peak is {peak / 2.15:.1f} fu/m, well above the divider peak",
        f"of {divider:.2f} fu/m, so an obstacle",
        f"the peak is only {peak / 131:.2f} fu/m",
        f"With $M_v$ = {m_v:g}: a deficit of 0.1 fu/m asks for −{0.1 / m_v:.2f} m/s²; "
        f"$-b_{{max}}$ at a deficit of {8 * m_v:.3f} fu/m.",
        f"| `obstacle_amplitude` | $A_{{OB}}$ | {a_ob:g} | fu | "
        f"lateral peak {peak / 2.15:.1f} fu/m",
        f"| `divider_amplitude` | $A_{{LD}}$ | {a_ld:g} | fu | "
        f"peak divider force {divider:.2f} fu/m",
        f"| `virtual_mass` | $M_v$ | {m_v:g} (0.25",
        f"0.1 fu/m deficit → −{0.1 / m_v:.2f} m/s²; full braking (8 m/s²) at a {8 * m_v:.3f} fu/m",
        f"| `lqr_q_heading_rate_s2prad2` | {v['controller.lqr_q_heading_rate_s2prad2']:g} |",
        f"| `emerged_clear_after_s` | {v['perception.emerged_clear_after_s']:.1f} |",
    ):
        assert s in text, s
