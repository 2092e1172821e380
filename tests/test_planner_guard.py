"""The guarded planner call (no SUMO): faults are the planner's, non-finite plans brake in lane."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from oapp_sumo.core.potential import RoadGeometry
from oapp_sumo.planning.planner import (
    EgoState,
    PerceivedObstacles,
    PFPlanner,
    PlannerInput,
)
from oapp_sumo.sim.planner_guard import (
    FALLBACK_DECEL_MPS2,
    PlannerError,
    brake_in_lane,
    guarded_plan,
)

ROAD = RoadGeometry(y_lower_m=-1.75, y_upper_m=8.75, lane_width_m=3.5)


def _input(y_m: float = 0.4, speed_mps: float = 25.0) -> PlannerInput:
    ego = EgoState(x_m=10.0, y_m=y_m, yaw_rad=0.0, speed_mps=speed_mps)
    return PlannerInput(1.0, ego, PerceivedObstacles.empty(), ROAD, desired_speed_mps=30.0)


class _Fixed(PFPlanner):
    """Returns ``self.answer(output of PF-OAPP)``."""

    def __init__(self, answer):
        super().__init__()
        self.answer = answer

    def plan(self, inp):
        return self.answer(super().plan(inp))


def test_a_good_plan_passes_unchanged() -> None:
    planner = PFPlanner()
    expected = PFPlanner().plan(_input())
    out, fallback = guarded_plan(planner, _input(), 0.05)
    assert not fallback
    assert out.speed_ref_mps == expected.speed_ref_mps
    np.testing.assert_array_equal(out.path.y_m, expected.path.y_m)


@pytest.mark.parametrize(
    ("answer", "words"),
    [
        (lambda out: "left", "returned str 'left'"),
        (lambda out: None, "returned NoneType"),
        (lambda out: dataclasses.replace(out, speed_ref_mps="fast"), "speed_ref_mps 'fast'"),
        (lambda out: dataclasses.replace(out, speed_ref_mps=True), "speed_ref_mps True"),
        (lambda out: dataclasses.replace(out, path="p"), "its path is str"),
        (
            lambda out: dataclasses.replace(out, path=dataclasses.replace(out.path, x_m=[1.0])),
            "path.x_m has shape (1,)",
        ),
        (lambda out: dataclasses.replace(out, diagnostics=None), "diagnostics of type NoneType"),
        (lambda out: 1 / 0, "raised ZeroDivisionError: division by zero"),
    ],
)
def test_an_unusable_answer_is_the_planners_fault(answer, words: str) -> None:
    with pytest.raises(PlannerError) as info:
        guarded_plan(_Fixed(answer), _input(), 0.05)
    message = str(info.value)
    assert words in message and "_Fixed" in message and "t = 1.00 s" in message
    assert "\n" not in message


@pytest.mark.parametrize(
    "answer",
    [
        lambda out: dataclasses.replace(out, speed_ref_mps=math.nan),
        lambda out: dataclasses.replace(out, speed_ref_mps=-math.inf),
        lambda out: dataclasses.replace(out, speed_ref_mps=-1.0),
        lambda out: dataclasses.replace(
            out, path=dataclasses.replace(out.path, yaw_rad=out.path.yaw_rad * math.nan)
        ),
    ],
)
def test_a_non_finite_plan_is_replaced_by_braking_in_lane(answer) -> None:
    out, fallback = guarded_plan(_Fixed(answer), _input(), 0.05)
    assert fallback
    assert out.diagnostics.extra == {"fallback": True}
    assert out.speed_ref_mps == pytest.approx(25.0 - FALLBACK_DECEL_MPS2 * 0.5)


def test_braking_in_lane_eases_to_the_lane_centre_and_stops_at_zero() -> None:
    out = brake_in_lane(_input(y_m=4.2), 0.05)  # in lane 1 (centre y = 3.5)
    p = out.path
    assert p.y_m[0] == pytest.approx(4.2) and p.y_m[-1] == pytest.approx(3.5)
    assert np.all(np.diff(p.x_m) > 0) and np.all(np.isfinite(p.yaw_rad))
    assert np.all(np.diff(p.y_m) <= 1e-12)  # straight towards the centre, no overshoot
    assert brake_in_lane(_input(speed_mps=1.0), 0.05).speed_ref_mps == 0.0
    # a step longer than the lead brakes by a * dt
    assert brake_in_lane(_input(), 1.0).speed_ref_mps == pytest.approx(25.0 - FALLBACK_DECEL_MPS2)
