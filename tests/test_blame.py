"""RSS blame of collisions (oapp_sumo.core.blame): hand-derived cases.

Cars are 4 m x 2 m unless said; with the default RSS parameters the lateral tolerance is
a_lat,max * rho = 0.2 m/s^2 * 1 s = 0.2 m/s.
"""

from __future__ import annotations

import pytest

from oapp_sumo.core.blame import (
    LABELS,
    CarState,
    Onset,
    collision_blame,
    contact_face,
    lateral_tolerance_mps,
)
from oapp_sumo.core.rss import RSSParams


def car(s: float, d: float = 0.0, vs: float = 20.0, vd: float = 0.0) -> CarState:
    return CarState(s_m=s, d_m=d, vs_mps=vs, vd_mps=vd, length_m=4.0, width_m=2.0)


def test_lateral_tolerance_is_the_speed_rss_allows_within_one_response_time() -> None:
    assert lateral_tolerance_mps() == pytest.approx(0.2)
    assert lateral_tolerance_mps(RSSParams(response_time_s=0.5, lat_accel_max_mps2=1.0)) == 0.5


def test_contact_face_by_which_gap_is_open() -> None:
    # same lane (d equal), 1 m bumper gap (centres 5 m apart, half lengths 2 + 2): front to rear
    assert contact_face(car(0.0), car(5.0)) == "rear_end"
    # side by side (s equal), 0.5 m side gap (centres 2.5 m apart, half widths 1 + 1)
    assert contact_face(car(0.0), car(0.0, d=2.5)) == "side_swipe"


def test_contact_face_both_gaps_open_the_one_closing_last() -> None:
    # bumper gap 1 m closing at 10 m/s: 0.1 s; side gap 0.5 m closing at 1 m/s: 0.5 s -> side
    assert contact_face(car(0.0, vs=30.0), car(5.0, d=2.5, vd=-1.0)) == "side_swipe"
    # same, closing across at 10 m/s: 0.05 s < 0.1 s -> the bumper gap closes last: rear end
    assert contact_face(car(0.0, vs=30.0), car(5.0, d=2.5, vd=-10.0)) == "rear_end"
    # no closing across: the bumper gap closes first, so the side gap closes last -> side
    assert contact_face(car(0.0, vs=30.0), car(5.0, d=2.5)) == "side_swipe"
    # no closing along: the bumper gap closes last -> rear end
    assert contact_face(car(0.0), car(5.0, d=2.5, vd=-1.0)) == "rear_end"


def test_contact_face_both_overlapping_the_shallower_overlap() -> None:
    # overlap along 4 - 3.5 = 0.5 m, across 2 - 1.0 = 1.0 m: the shallower is along -> rear end
    assert contact_face(car(0.0), car(3.5, d=1.0)) == "rear_end"
    # overlap along 4 - 1 = 3 m, across 2 - 1.8 = 0.2 m -> side
    assert contact_face(car(0.0), car(1.0, d=1.8)) == "side_swipe"


def test_ego_runs_into_the_car_ahead_is_the_ego_s_fault() -> None:
    b = collision_blame(car(0.0, vs=25.0), car(4.5, vs=10.0))
    assert (b.face, b.fault, b.ego_role, b.label) == ("rear_end", "ego", "rear", "ego_rear_ended")
    assert b.ego_at_fault


def test_a_car_from_behind_runs_into_the_ego_is_its_fault() -> None:
    b = collision_blame(car(10.0, vs=10.0), car(5.5, vs=25.0))
    assert (b.face, b.fault, b.ego_role, b.label) == (
        "rear_end",
        "other",
        "front",
        "rear_ended_by_other",
    )
    assert not b.ego_at_fault


def test_cut_in_too_close_then_rear_end_is_the_cutting_car_s_fault() -> None:
    # blame time: the other, 6 m ahead and a lane to the left, moves right at 2.5 m/s into the
    # ego's lane while the gap along is unsafe (lateral became unsafe last)
    onset = Onset(car(0.0), car(6.0, d=3.2, vd=-2.5), "lateral")
    b = collision_blame(car(0.0, vs=20.0), car(4.4, d=0.3, vs=15.0), onset)
    assert (b.face, b.fault, b.label) == ("rear_end", "other", "cut_in_by_other")
    assert not b.ego_at_fault


def test_ego_cutting_in_front_of_a_car_is_the_ego_s_fault() -> None:
    onset = Onset(car(6.0, d=3.2, vd=-2.5), car(0.0), "lateral")
    b = collision_blame(car(4.4, d=0.3, vs=15.0), car(0.0, vs=20.0), onset)
    assert (b.face, b.fault, b.ego_role, b.label) == ("rear_end", "ego", "front", "ego_cut_in")


def test_a_longitudinal_onset_leaves_a_rear_end_with_the_rear_car() -> None:
    # the other changed lanes long before (lateral unsafe already) and the ego closed in later
    onset = Onset(car(0.0, vs=25.0), car(30.0, vd=-0.5, vs=15.0), "longitudinal")
    b = collision_blame(car(0.0, vs=25.0), car(4.5, vs=15.0), onset)
    assert b.label == "ego_rear_ended"


def test_a_lateral_onset_where_the_rear_car_moved_too_stays_with_the_rear_car() -> None:
    # both moved towards each other at the blame time: not a cut-in, the rear car's fault
    onset = Onset(car(0.0, d=0.0, vd=1.0), car(6.0, d=3.2, vd=-2.0), "lateral")
    assert collision_blame(car(0.0), car(4.5, d=0.5), onset).label == "ego_rear_ended"


def test_lateral_speed_below_the_tolerance_is_no_move() -> None:
    # the front car drifts towards the ego at 0.15 m/s < 0.2 m/s: no cut-in
    onset = Onset(car(0.0), car(6.0, d=2.5, vd=-0.15), "lateral")
    assert collision_blame(car(0.0), car(4.5, d=0.2), onset).label == "ego_rear_ended"


def test_side_swipe_the_car_moving_sideways_is_at_fault() -> None:
    # ego on the right moving left at 1 m/s into the car beside it (side gap 0.1 m)
    b = collision_blame(car(0.0, vd=1.0), car(1.0, d=2.1))
    assert (b.face, b.fault, b.ego_role, b.label) == (
        "side_swipe",
        "ego",
        "side",
        "ego_side_swiped",
    )
    # the car on the left moves right into the ego
    b = collision_blame(car(0.0), car(1.0, d=2.1, vd=-1.0))
    assert (b.fault, b.label) == ("other", "side_swiped_by_other")
    # a car on the right moving left (positive d-speed) into the ego
    b = collision_blame(car(0.0), car(1.0, d=-2.1, vd=1.0))
    assert b.label == "side_swiped_by_other"


def test_side_swipe_moving_away_is_not_towards() -> None:
    # the ego moves left, away from the car on its right which moves left faster into it
    b = collision_blame(car(0.0, vd=0.5), car(1.0, d=-2.1, vd=1.5))
    assert b.label == "side_swiped_by_other"


def test_side_swipe_both_moving_towards_each_other_both_at_fault() -> None:
    b = collision_blame(car(0.0, vd=0.5), car(1.0, d=2.1, vd=-0.5))
    assert (b.fault, b.label) == ("both", "both_side_swiped")
    assert b.ego_at_fault


def test_side_swipe_judged_at_the_onset_when_nobody_moves_before_contact() -> None:
    onset = Onset(car(0.0), car(1.0, d=3.0, vd=-1.0), "lateral")
    b = collision_blame(car(0.0), car(1.0, d=2.1), onset)
    assert b.label == "side_swiped_by_other"


def test_side_swipe_with_no_lateral_motion_falls_to_the_rear_car() -> None:
    assert collision_blame(car(0.0), car(1.0, d=2.1)).label == "ego_side_swiped"
    assert collision_blame(car(1.0), car(0.0, d=2.1)).label == "side_swiped_by_other"


def test_every_label_is_listed() -> None:
    seen = {
        collision_blame(car(0.0, vs=25.0), car(4.5)).label,
        collision_blame(car(10.0), car(5.5, vs=25.0)).label,
        collision_blame(car(0.0, vd=1.0), car(1.0, d=2.1)).label,
        collision_blame(car(0.0), car(1.0, d=2.1, vd=-1.0)).label,
        collision_blame(car(0.0, vd=0.5), car(1.0, d=2.1, vd=-0.5)).label,
    }
    assert seen <= set(LABELS)
    for label in LABELS:
        assert label.startswith(("ego_", "both_")) != label.endswith("_by_other")
