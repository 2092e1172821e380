"""RSS blame of a collision: who hit whom, and who is at fault (pure; road frame).

Responsibility-sensitive safety (Shalev-Shwartz, Shammah & Shashua 2017, Sec. 3) judges a
collision by the *blame time*: the step at which the situation between the two cars became
dangerous (both the longitudinal and the lateral gap unsafe, :func:`oapp_sumo.core.rss.rss_state`),
and by what made it so:

- **longitudinal** (the lateral gap was already unsafe, i.e. the cars share a lane, and the
  longitudinal gap shrank below the safe distance): the rear car must brake, so a rear-end
  collision is the rear car's fault;
- **lateral** (the longitudinal gap was already unsafe and a car moved sideways into it: a
  cut-in or a lane change too close): the car that moved towards the other is at fault, also
  when the rear car then runs into the car that cut in.

Both cars must answer lateral danger by stopping their lateral motion towards each other,
so in a side-swipe the car still moving sideways towards the other just before contact (faster
than :func:`lateral_tolerance_mps`, the lateral speed RSS lets a car reach within one response
time) did not respond properly and is at fault; when both are, both are.

Inputs are the two cars' states in the road frame (``s`` along the road, ``d`` positive to the
left; box centres, velocities along and across the road) just before contact, and the states
at the blame time with its cause (:class:`Onset`); without an onset (a car that was already in
danger when first seen) the states just before contact stand for it and the cause is
``"both"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from oapp_sumo.core.rss import DEFAULT_RSS_PARAMS, RSSParams

__all__ = ["Blame", "CarState", "Onset", "collision_blame", "contact_face", "lateral_tolerance_mps"]

Cause = Literal["longitudinal", "lateral", "both"]
Face = Literal["rear_end", "side_swipe"]
Fault = Literal["ego", "other", "both"]

#: the blame labels, from the ego's side (``ego_*`` and ``both_*`` put the ego at fault)
LABELS = (
    "ego_rear_ended",  # the ego ran into the car ahead
    "ego_cut_in",  # the ego moved in front of a car too close, which ran into it
    "ego_side_swiped",  # the ego moved sideways into a car beside it
    "both_side_swiped",  # both moved sideways towards each other
    "rear_ended_by_other",  # a car behind ran into the ego
    "cut_in_by_other",  # a car cut in front of the ego too close, the ego ran into it
    "side_swiped_by_other",  # a car beside moved sideways into the ego
)


@dataclass(frozen=True)
class CarState:
    """One car in the road frame: box centre [m], velocity along / across the road [m/s]
    (across: positive to the left), box length and width [m]."""

    s_m: float
    d_m: float
    vs_mps: float
    vd_mps: float
    length_m: float
    width_m: float


@dataclass(frozen=True)
class Onset:
    """The blame time: the two cars' states at the first dangerous step, and ``cause``, the
    gap that became unsafe last (``"both"``: both in the same step, or unknown)."""

    ego: CarState
    other: CarState
    cause: Cause


@dataclass(frozen=True)
class Blame:
    """A collision judged: its ``face``, who is at ``fault``, the ego's ``role`` in it and the
    ``label`` (one of :data:`LABELS`)."""

    face: Face
    fault: Fault
    ego_role: Literal["rear", "front", "side"]
    label: str

    @property
    def ego_at_fault(self) -> bool:
        return self.fault in ("ego", "both")


def lateral_tolerance_mps(params: RSSParams = DEFAULT_RSS_PARAMS) -> float:
    """[m/s] lateral speed below which a car counts as holding its lateral position:
    ``a_lat,max * rho``, what RSS lets any car reach within one response time."""
    return params.lat_accel_max_mps2 * params.response_time_s


def _gaps(a: CarState, b: CarState) -> tuple[float, float]:
    """Signed bumper gap along and side gap across the road [m] (negative: overlapping)."""
    gx = abs(b.s_m - a.s_m) - 0.5 * (a.length_m + b.length_m)
    gy = abs(b.d_m - a.d_m) - 0.5 * (a.width_m + b.width_m)
    return gx, gy


def _towards(mover: CarState, other: CarState) -> float:
    """[m/s] ``mover``'s lateral speed towards ``other`` (negative: away; 0 side by side)."""
    side = math.copysign(1.0, other.d_m - mover.d_m) if other.d_m != mover.d_m else 0.0
    return side * mover.vd_mps


def contact_face(ego: CarState, other: CarState) -> Face:
    """Where two cars about to touch meet: front to rear (``rear_end``) or side to side.

    The gap that closes last is the face of contact: already overlapping across the road
    and apart along it is a rear end, and vice versa; when both gaps are open the one with
    the longer time to close (gap / closing speed) decides; when both overlap the shallower
    overlap does (as in a separating-axis test).
    """
    gx, gy = _gaps(ego, other)
    if gx > 0.0 and gy <= 0.0:
        return "rear_end"
    if gy > 0.0 and gx <= 0.0:
        return "side_swipe"
    if gx <= 0.0 and gy <= 0.0:
        return "rear_end" if -gx <= -gy else "side_swipe"
    rear, front = (ego, other) if ego.s_m <= other.s_m else (other, ego)
    closing_x = rear.vs_mps - front.vs_mps
    closing_y = _towards(ego, other) + _towards(other, ego)
    tx = gx / closing_x if closing_x > 0.0 else math.inf
    ty = gy / closing_y if closing_y > 0.0 else math.inf
    return "rear_end" if tx >= ty else "side_swipe"


def collision_blame(
    ego: CarState,
    other: CarState,
    onset: Onset | None = None,
    params: RSSParams = DEFAULT_RSS_PARAMS,
) -> Blame:
    """Judge a collision between the ego and ``other`` from their states just before contact
    and the blame time ``onset`` (see the module for the rules)."""
    onset = onset or Onset(ego, other, "both")
    tol = lateral_tolerance_mps(params)
    face = contact_face(ego, other)
    ego_behind = ego.s_m <= other.s_m
    if face == "rear_end":
        rear_is_ego = ego_behind
        rear, front = (onset.ego, onset.other) if rear_is_ego else (onset.other, onset.ego)
        cut_in = (
            onset.cause == "lateral"
            and _towards(front, rear) > tol
            and _towards(rear, front) <= tol
        )
        at_fault_is_ego = (not rear_is_ego) if cut_in else rear_is_ego
        if rear_is_ego:
            label = "cut_in_by_other" if cut_in else "ego_rear_ended"
        else:
            label = "ego_cut_in" if cut_in else "rear_ended_by_other"
        return Blame(
            face, "ego" if at_fault_is_ego else "other", "rear" if rear_is_ego else "front", label
        )
    # side-swipe: who still moved sideways towards the other (just before contact, else at onset)
    fault: Fault | None = None
    for e, o in ((ego, other), (onset.ego, onset.other)):
        ego_moves, other_moves = _towards(e, o) > tol, _towards(o, e) > tol
        if ego_moves or other_moves:
            fault = "both" if ego_moves and other_moves else ("ego" if ego_moves else "other")
            break
    if fault is None:  # nobody moved sideways: the longitudinal rule, the rear car's fault
        fault = "ego" if ego_behind else "other"
    label = {"ego": "ego_side_swiped", "other": "side_swiped_by_other", "both": "both_side_swiped"}
    return Blame(face, fault, "side", label[fault])
