"""Tests of the perception labels and their history (oapp_sumo.core.perception)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from oapp_sumo.core.occlusion import SensorParams
from oapp_sumo.core.perception import (
    TIME_TOL_S,
    EmergenceEvent,
    Label,
    Perception,
    PerceptionFrame,
    PerceptionParams,
)

VIS, OCC, EMG, OUT = Label.VISIBLE, Label.OCCLUDED, Label.EMERGED, Label.OUT_OF_RANGE
DT = 0.1
SENSOR = (0.0, 0.0)
OCCLUDER = [10.0, 0.0, 4.5, 1.8, 0.0]


def car(x: float, y: float) -> list[float]:
    return [x, y, 4.5, 1.8, 0.0]


def step(
    p: Perception,
    t: float,
    vehicles: dict[str, list[float]],
    safe=None,
    heading=0.0,
    closing=None,
):
    ids = list(vehicles)
    boxes = np.array([vehicles[i] for i in ids]).reshape(-1, 5)
    rss = None if safe is None else np.array([safe.get(i, False) for i in ids], dtype=bool)
    if closing is None:
        return p.update(t, SENSOR, heading, ids, boxes, rss)
    near = np.array([closing.get(i, False) for i in ids], dtype=bool)
    return p.update(t, SENSOR, heading, ids, boxes, rss, closing=near)


def target_y(k: int, hidden_steps: int) -> float:
    """Behind the occluder for hidden_steps steps, then beside it (visible)."""
    return 0.0 if k < hidden_steps else 3.0


# ------------------------------------------------------------------------------ emergence
def test_target_moving_out_of_the_blind_area_emerges_once():
    p = Perception(SensorParams(), PerceptionParams(min_occluded_s=0.1))
    labels, emerged_now = [], []
    for k in range(12):
        t = k * DT
        f = step(p, t, {"occ": OCCLUDER, "tgt": car(20.0, target_y(k, 5))})
        assert f.label_of("occ") == VIS
        labels.append(f.label_of("tgt"))
        emerged_now.append(f.emerged_now)
    assert labels == [OCC] * 5 + [EMG] * 7  # rss_safe None: the label is not cleared
    assert emerged_now == [()] * 5 + [("tgt",)] + [()] * 6
    assert p.events == [EmergenceEvent(5 * DT, "tgt")]
    assert p.events[0] == (5 * DT, "tgt")  # a plain (time_s, id) pair as well


def test_frame_contents_at_emergence():
    p = Perception()
    step(p, 0.0, {"occ": OCCLUDER, "tgt": car(20, 0)})
    f0 = step(p, 0.5, {"occ": OCCLUDER, "tgt": car(20, 0)})
    assert f0.occluded_count == 1 and f0.emerged_count == 0
    assert f0.perceived_mask.tolist() == [True, False]
    assert f0.visible_fraction.tolist() == [1.0, 0.0]
    f = step(p, 1.0, {"occ": OCCLUDER, "tgt": car(20, 1.5)})  # partly visible now
    assert isinstance(f, PerceptionFrame)
    assert f.ids == ("occ", "tgt")
    assert f.labels.dtype == np.int8
    assert f.labels.tolist() == [VIS, EMG]
    assert f.perceived_mask.tolist() == [True, True]
    assert f.emerged_mask.tolist() == [False, True]
    assert f.occluded_count == 0 and f.emerged_count == 1
    assert f.emerged_now == ("tgt",)
    assert f.time_s == 1.0
    assert 0.0 < f.visible_fraction[1] < 1.0
    with pytest.raises(ValueError):
        f.labels[0] = 3  # read-only
    with pytest.raises(KeyError):
        f.label_of("nobody")


def test_short_occlusion_is_not_an_emergence():
    p = Perception(params=PerceptionParams(min_occluded_s=0.25))
    labels = [
        step(p, k * DT, {"occ": OCCLUDER, "tgt": car(20, target_y(k, 2))}).label_of("tgt")
        for k in range(5)
    ]
    # occluded from t = 0.0, visible at t = 0.2: 0.2 s < 0.25 s
    assert labels == [OCC, OCC, VIS, VIS, VIS]
    assert p.events == []


def test_minimum_occluded_duration_is_inclusive_with_float_slack():
    p = Perception(params=PerceptionParams(min_occluded_s=0.1))
    assert 0.3 - 0.2 < 0.1  # the float difference the slack is for
    step(p, 0.2, {"occ": OCCLUDER, "tgt": car(20, 0)})
    f = step(p, 0.3, {"occ": OCCLUDER, "tgt": car(20, 3)})
    assert f.label_of("tgt") == EMG
    assert TIME_TOL_S < 1e-6


def test_first_seen_occluded_then_visible_counts_as_emergence():
    p = Perception()
    step(p, 0.0, {"occ": OCCLUDER})
    step(p, 0.1, {"occ": OCCLUDER, "tgt": car(20, 0)})  # enters the simulation hidden
    step(p, 0.2, {"occ": OCCLUDER, "tgt": car(20, 0)})
    f = step(p, 0.3, {"occ": OCCLUDER, "tgt": car(20, 3)})
    assert f.label_of("tgt") == EMG
    assert p.events == [(0.3, "tgt")]


def test_first_seen_visible_is_visible():
    p = Perception()
    f = step(p, 0.0, {"occ": OCCLUDER, "tgt": car(20, 3)})
    assert f.labels.tolist() == [VIS, VIS]
    assert f.emerged_now == ()


# ------------------------------------------------------------------ range and field of view
def test_entering_the_range_is_visible_not_emerged():
    p = Perception(SensorParams(range_m=50.0))
    labels = []
    for k in range(8):
        x = 60.0 - 2.0 * k  # near end crosses 50 m between k = 3 and k = 4
        f = step(p, k * DT, {"tgt": car(x, 0)})
        labels.append(f.label_of("tgt"))
        if labels[-1] == OUT:
            assert f.visible_fraction.tolist() == [0.0]
            assert f.perceived_mask.tolist() == [False]
    assert labels == [OUT] * 4 + [VIS] * 4
    assert p.events == []


def test_entering_the_field_of_view_is_visible_not_emerged():
    p = Perception(SensorParams(range_m=100.0, fov_rad=math.pi / 2))
    labels = []
    for k in range(6):
        heading = math.radians(90 - 15 * k)  # sensor turns towards the car at (30, 0)
        labels.append(step(p, k * DT, {"tgt": car(30, 0)}, heading=heading).label_of("tgt"))
    assert labels == [OUT, OUT, OUT, VIS, VIS, VIS]  # the near corner is 1.9 deg off the centre
    assert p.events == []


def test_occluded_then_out_of_range_then_visible_is_not_an_emergence():
    p = Perception(SensorParams(range_m=50.0))
    seq = [
        ({"occ": OCCLUDER, "tgt": car(40, 0)}, OCC),
        ({"occ": OCCLUDER, "tgt": car(40, 0)}, OCC),
        ({"occ": OCCLUDER, "tgt": car(60, 0)}, OUT),  # leaves the range while hidden
        ({"occ": OCCLUDER, "tgt": car(45, 7)}, VIS),  # comes back visible
    ]
    for k, (vehicles, expected) in enumerate(seq):
        assert step(p, k * DT, vehicles).label_of("tgt") == expected
    assert p.events == []


def test_out_of_range_overrides_occlusion():
    p = Perception(SensorParams(range_m=15.0))
    f = step(p, 0.0, {"occ": OCCLUDER, "tgt": car(20, 0)})
    assert f.labels.tolist() == [VIS, OUT]


def test_emerged_vehicle_leaving_the_range_loses_the_label():
    p = Perception(SensorParams(range_m=50.0))
    step(p, 0.0, {"occ": OCCLUDER, "tgt": car(40, 0)})
    assert step(p, 0.5, {"occ": OCCLUDER, "tgt": car(40, 7)}).label_of("tgt") == EMG
    assert step(p, 0.6, {"occ": OCCLUDER, "tgt": car(60, 7)}).label_of("tgt") == OUT
    assert step(p, 0.7, {"occ": OCCLUDER, "tgt": car(45, 7)}).label_of("tgt") == VIS
    assert len(p.events) == 1


# --------------------------------------------------------------------------- clearing
def emerge_at(p: Perception, t_emerge: float) -> None:
    step(p, t_emerge - 0.5, {"occ": OCCLUDER, "tgt": car(20, 0)})
    f = step(p, t_emerge, {"occ": OCCLUDER, "tgt": car(20, 3)}, safe={"tgt": True})
    assert f.label_of("tgt") == EMG


def test_emerged_clears_after_continuous_rss_safety():
    p = Perception(params=PerceptionParams(emerged_clear_after_s=1.0))
    emerge_at(p, 2.0)  # the safe run starts at the emergence update
    labels = []
    for k in range(1, 15):
        t = 2.0 + k * DT
        f = step(p, t, {"occ": OCCLUDER, "tgt": car(20, 3)}, safe={"tgt": True})
        labels.append(f.label_of("tgt"))
    assert labels == [EMG] * 9 + [VIS] * 5  # VISIBLE from t = 3.0 on


def test_unsafe_update_restarts_the_clearing_run():
    p = Perception(params=PerceptionParams(emerged_clear_after_s=0.5))
    emerge_at(p, 1.0)
    safe_seq = [True, True, False, True, True, True, True, True, True]
    labels = []
    for k, ok in enumerate(safe_seq, start=1):
        t = 1.0 + k * DT
        f = step(p, t, {"occ": OCCLUDER, "tgt": car(20, 3)}, safe={"tgt": ok})
        labels.append(f.label_of("tgt"))
    # the run restarts at t = 1.4 and reaches 0.5 s at t = 1.9
    assert labels == [EMG, EMG, EMG, EMG, EMG, EMG, EMG, EMG, VIS]


def test_rss_safe_none_never_clears():
    p = Perception(params=PerceptionParams(emerged_clear_after_s=0.2))
    emerge_at(p, 1.0)
    for k in range(1, 30):
        assert step(p, 1.0 + k * DT, {"occ": OCCLUDER, "tgt": car(20, 3)}).label_of("tgt") == EMG


def test_zero_clear_time_still_reports_the_emergence():
    p = Perception(params=PerceptionParams(emerged_clear_after_s=0.0))
    emerge_at(p, 1.0)  # asserts EMERGED in the emergence frame
    f = step(p, 1.1, {"occ": OCCLUDER, "tgt": car(20, 3)}, safe={"tgt": True})
    assert f.label_of("tgt") == VIS


def test_cleared_vehicle_can_emerge_again_after_new_occlusion():
    p = Perception(params=PerceptionParams(emerged_clear_after_s=0.2, min_occluded_s=0.1))
    emerge_at(p, 1.0)
    step(p, 1.1, {"occ": OCCLUDER, "tgt": car(20, 3)}, safe={"tgt": True})
    assert step(p, 1.2, {"occ": OCCLUDER, "tgt": car(20, 3)}, {"tgt": True}).label_of("tgt") == VIS
    assert step(p, 1.3, {"occ": OCCLUDER, "tgt": car(20, 0)}).label_of("tgt") == OCC
    assert step(p, 1.4, {"occ": OCCLUDER, "tgt": car(20, 0)}).label_of("tgt") == OCC
    assert step(p, 1.5, {"occ": OCCLUDER, "tgt": car(20, 3)}).label_of("tgt") == EMG
    assert [e.time_s for e in p.events] == [1.0, 1.5]


# ----------------------------------------------------------------------- re-occlusion
def test_emerged_vehicle_occluded_again():
    p = Perception(params=PerceptionParams(min_occluded_s=0.25))
    emerge_at(p, 1.0)
    ys = [0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 3.0]
    labels = [
        step(p, 1.0 + k * DT, {"occ": OCCLUDER, "tgt": car(20, y)}).label_of("tgt")
        for k, y in enumerate(ys, start=1)
    ]
    # Hidden again at 1.1: the short 0.2 s occlusion that ends at 1.3 keeps EMERGED (no new
    # event); the 0.3 s one from 1.4 to 1.7 is a new emergence.
    assert labels == [OCC, OCC, EMG, OCC, OCC, OCC, EMG]
    assert [e.time_s for e in p.events] == pytest.approx([1.0, 1.7])


def test_one_step_flicker_keeps_the_emerged_label():
    p = Perception(params=PerceptionParams(min_occluded_s=0.15, emerged_clear_after_s=1.0))
    emerge_at(p, 1.0)
    ys = [3.0, 0.0, 3.0, 3.0]  # hidden at 1.2 only: 0.1 s < min_occluded_s when it shows at 1.3
    labels = [
        step(p, 1.0 + k * DT, {"occ": OCCLUDER, "tgt": car(20, y)}).label_of("tgt")
        for k, y in enumerate(ys, start=1)
    ]
    assert labels == [EMG, OCC, EMG, EMG]  # not dropped to VISIBLE after the flicker
    assert [e.time_s for e in p.events] == [1.0]  # and no new emergence


def test_flicker_restarts_the_clearing_run():
    p = Perception(params=PerceptionParams(min_occluded_s=0.15, emerged_clear_after_s=0.3))
    emerge_at(p, 1.0)
    ys = [3.0, 0.0, 3.0, 3.0, 3.0, 3.0]
    labels = [
        step(p, 1.0 + k * DT, {"occ": OCCLUDER, "tgt": car(20, y)}, safe={"tgt": True}).label_of(
            "tgt"
        )
        for k, y in enumerate(ys, start=1)
    ]
    # the run starts again when the car shows at 1.3 and reaches 0.3 s at 1.6
    assert labels == [EMG, OCC, EMG, EMG, EMG, VIS]


def test_flicker_before_leaving_the_range_does_not_bring_the_label_back():
    p = Perception(SensorParams(range_m=50.0), PerceptionParams(min_occluded_s=0.25))
    step(p, 0.0, {"occ": OCCLUDER, "tgt": car(40, 0)})
    assert step(p, 0.5, {"occ": OCCLUDER, "tgt": car(40, 7)}).label_of("tgt") == EMG
    assert step(p, 0.6, {"occ": OCCLUDER, "tgt": car(40, 0)}).label_of("tgt") == OCC
    assert step(p, 0.7, {"occ": OCCLUDER, "tgt": car(60, 0)}).label_of("tgt") == OUT
    assert step(p, 0.8, {"occ": OCCLUDER, "tgt": car(45, 7)}).label_of("tgt") == VIS


# ---------------------------------------------------------------------------- closing
def test_closing_vehicle_is_not_cleared_while_it_closes():
    p = Perception(params=PerceptionParams(emerged_clear_after_s=0.3))
    emerge_at(p, 1.0)
    labels = []
    for k in range(1, 11):
        near = k <= 5  # closes on the ego until 1.5, then no longer
        f = step(
            p,
            1.0 + k * DT,
            {"occ": OCCLUDER, "tgt": car(20, 3)},
            {"tgt": True},
            closing={"tgt": near},
        )
        labels.append(f.label_of("tgt"))
    # RSS-safe all along; the quiet run starts at 1.6 and reaches 0.3 s at 1.9
    assert labels == [EMG] * 8 + [VIS] * 2


def test_emerging_safe_then_unsafe_later_keeps_the_label():
    # the car emerges at a safe distance but closes; it turns unsafe 3.1 s later
    p = Perception(params=PerceptionParams(emerged_clear_after_s=3.0))
    emerge_at(p, 1.0)
    for k in range(1, 31):
        f = step(
            p,
            1.0 + k * DT,
            {"occ": OCCLUDER, "tgt": car(20, 3)},
            {"tgt": True},
            closing={"tgt": True},
        )
        assert f.label_of("tgt") == EMG
    f = step(p, 4.1, {"occ": OCCLUDER, "tgt": car(20, 3)}, {"tgt": False}, closing={"tgt": True})
    assert f.label_of("tgt") == EMG


def test_closing_none_means_not_closing():
    p = Perception(params=PerceptionParams(emerged_clear_after_s=0.2))
    emerge_at(p, 1.0)
    f = None
    for k in range(1, 3):
        f = step(p, 1.0 + k * DT, {"occ": OCCLUDER, "tgt": car(20, 3)}, {"tgt": True}, closing={})
    assert f is not None and f.label_of("tgt") == VIS


def test_two_occluders_together_and_several_targets():
    p = Perception()
    a = [10.0, 0.8, 4.0, 1.8, 0.0]
    b = [16.0, -0.8, 4.0, 1.8, 0.0]
    vehicles = {"a": a, "b": b, "t1": car(30, 0), "t2": car(30, 7)}
    f = step(p, 0.0, vehicles)
    assert f.labels.tolist() == [VIS, VIS, OCC, VIS]
    vehicles["b"] = [16.0, -4.0, 4.0, 1.8, 0.0]  # b pulls away: t1 shows below a
    f = step(p, 0.5, vehicles)
    assert f.labels.tolist() == [VIS, VIS, EMG, VIS]
    assert f.emerged_now == ("t1",)


# -------------------------------------------------------------------- history and events
def test_disappearing_vehicle_drops_its_history():
    p = Perception()
    step(p, 0.0, {"occ": OCCLUDER, "tgt": car(20, 0)})
    step(p, 0.5, {"occ": OCCLUDER, "tgt": car(20, 0)})
    assert p.tracked_ids == {"occ", "tgt"}
    f = step(p, 0.6, {"occ": OCCLUDER})  # tgt left the simulation
    assert p.tracked_ids == {"occ"}
    assert f.ids == ("occ",)
    f = step(p, 0.7, {"occ": OCCLUDER, "tgt": car(20, 3)})  # same id comes back: new vehicle
    assert f.label_of("tgt") == VIS
    assert p.events == []


def test_order_of_ids_does_not_matter_between_updates():
    p = Perception()
    step(p, 0.0, {"occ": OCCLUDER, "tgt": car(20, 0), "x": car(-30, 5)})
    f = step(p, 0.5, {"x": car(-30, 5), "tgt": car(20, 3), "occ": OCCLUDER})
    assert f.ids == ("x", "tgt", "occ")
    assert f.labels.tolist() == [VIS, EMG, VIS]


def test_empty_updates_and_reset():
    p = Perception()
    f = step(p, 0.0, {})
    assert f.ids == () and f.labels.shape == (0,) and f.occluded_count == 0
    emerge_at(p, 1.0)
    assert len(p.events) == 1
    events = p.events
    events.clear()  # a copy
    assert len(p.events) == 1
    p.reset()
    assert p.events == [] and p.tracked_ids == frozenset()
    step(p, 0.0, {"tgt": car(20, 0)})  # time may restart after a reset


# --------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"emerged_clear_after_s": -1.0}, "emerged_clear_after_s"),
        ({"emerged_clear_after_s": math.nan}, "emerged_clear_after_s"),
        ({"emerged_clear_after_s": math.inf}, "emerged_clear_after_s"),
        ({"min_occluded_s": -0.1}, "min_occluded_s"),
        ({"min_occluded_s": math.nan}, "min_occluded_s"),
        ({"min_occluded_s": "0.1"}, "min_occluded_s"),
        ({"occlusion_angle_tol_rad": -1e-3}, "occlusion_angle_tol_rad"),
    ],
)
def test_perception_params_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        PerceptionParams(**kwargs)


def test_perception_params_defaults():
    p = PerceptionParams()
    assert p.emerged_clear_after_s == 1.0 and p.min_occluded_s == 0.1


def test_update_validation():
    p = Perception()
    step(p, 1.0, {"tgt": car(20, 0)})
    with pytest.raises(ValueError, match="time_s"):
        step(p, 0.9, {"tgt": car(20, 0)})
    with pytest.raises(ValueError, match="time_s"):
        step(p, math.nan, {"tgt": car(20, 0)})
    with pytest.raises(ValueError, match="unique"):
        p.update(2.0, SENSOR, 0.0, ["a", "a"], np.array([car(20, 0), car(30, 0)]))
    with pytest.raises(ValueError, match="boxes"):
        p.update(2.0, SENSOR, 0.0, ["a", "b"], np.array([car(20, 0)]))
    with pytest.raises(ValueError, match="rss_safe"):
        p.update(2.0, SENSOR, 0.0, ["a"], np.array([car(20, 0)]), np.array([1.0]))
    with pytest.raises(ValueError, match="rss_safe"):
        p.update(2.0, SENSOR, 0.0, ["a"], np.array([car(20, 0)]), np.array([True, False]))
    with pytest.raises(ValueError, match="closing"):
        p.update(2.0, SENSOR, 0.0, ["a"], np.array([car(20, 0)]), None, closing=np.array([1.0]))
    with pytest.raises(ValueError, match="sensor_params"):
        Perception(sensor_params=PerceptionParams())
    with pytest.raises(ValueError, match="params"):
        Perception(params=SensorParams())
    # a rejected update leaves the history untouched
    f = step(p, 1.0, {"tgt": car(20, 0)})
    assert f.label_of("tgt") == VIS


# ---------------------------------------------- hidden_until_detected (the paper-timing option)
UNTIL_DETECTED = PerceptionParams(min_occluded_s=0.1, hidden_until_detected=True)


def test_hidden_until_detected_beyond_range_then_detected_is_an_emergence():
    """Hidden by the occluder beyond the range, out of its shadow still beyond the range, then
    in range: OCCLUDED throughout and an emergence at the detection (the option on)."""
    p = Perception(SensorParams(range_m=50.0), UNTIL_DETECTED)
    seq = [
        ({"occ": OCCLUDER, "tgt": car(60, 0)}, OCC),  # beyond the range, in the shadow
        ({"occ": OCCLUDER, "tgt": car(60, 0)}, OCC),
        ({"occ": OCCLUDER, "tgt": car(60, 7)}, OCC),  # out of the shadow, not yet detected
        ({"occ": OCCLUDER, "tgt": car(45, 7)}, EMG),  # in range and unoccluded: detected
    ]
    for k, (vehicles, expected) in enumerate(seq):
        assert step(p, k * DT, vehicles).label_of("tgt") == expected, k
    assert p.events == [EmergenceEvent(pytest.approx(0.3), "tgt")]


def test_hidden_until_detected_is_off_by_default():
    p = Perception(SensorParams(range_m=50.0), PerceptionParams(min_occluded_s=0.1))
    labels = [
        step(p, k * DT, {"occ": OCCLUDER, "tgt": car(x, y)}).label_of("tgt")
        for k, (x, y) in enumerate([(60, 0), (60, 0), (60, 7), (45, 7)])
    ]
    assert labels == [OUT, OUT, OUT, VIS]
    assert p.events == []


def test_hidden_until_detected_never_hidden_car_entering_the_range_is_visible():
    p = Perception(SensorParams(range_m=50.0), UNTIL_DETECTED)
    labels = [
        step(p, k * DT, {"tgt": car(x, 0)}).label_of("tgt") for k, x in enumerate((60, 55, 45))
    ]
    assert labels == [OUT, OUT, VIS]
    assert p.events == []


# ------------------------------------------- gaps found by mutation testing (docs/testing.md)
def test_messages_start_with_the_argument_name():
    with pytest.raises(ValueError, match=r"^sensor_params must be a SensorParams$"):
        Perception(sensor_params={"range_m": 5})
    with pytest.raises(ValueError, match=r"^params must be a PerceptionParams$"):
        Perception(params=SensorParams())
    p = Perception()
    with pytest.raises(ValueError, match=r"^time_s must be finite"):
        step(p, math.nan, {"tgt": car(20, 0)})
    with pytest.raises(ValueError, match=r"^ids must be unique$"):
        p.update(0.0, SENSOR, 0.0, ["a", "a"], np.array([car(20, 0), car(30, 0)]))
    f = step(p, 0.0, {"tgt": car(20, 0)})
    with pytest.raises(KeyError) as err:
        f.label_of("nobody")
    assert err.value.args == ("nobody",)


def test_empty_update_accepts_any_empty_boxes():
    p = Perception()
    for empty in ([], np.zeros(0), np.zeros((0, 5))):
        f = p.update(0.0, SENSOR, 0.0, [], empty)
        assert f.ids == () and f.labels.shape == (0,)


def test_occlusion_angle_tolerance_reaches_the_occlusion_test():
    """The car at (20, 1.5) shows a sliver of about 0.02 rad past the occluder: visible with
    the default tolerance (1e-6 rad), occluded with 0.05 rad."""
    scene = {"occ": OCCLUDER, "tgt": car(20, 1.5)}
    assert step(Perception(), 0.0, scene).labels.tolist() == [VIS, VIS]
    wide = Perception(params=PerceptionParams(occlusion_angle_tol_rad=0.05))
    assert step(wide, 0.0, scene).labels.tolist() == [VIS, OCC]
