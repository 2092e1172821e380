"""Phantom vehicles: cars that may hide in the blind area, and the speed they allow the ego.

Pure numpy geometry in the *road frame* of :mod:`oapp_sumo.core.potential` (X along the road,
Y positive to the left, metres; the perceived vehicles as axis-aligned boxes there, which is
exact on a straight road and a good approximation on gentle bends). Our extension, not in the
paper (``docs/equations.md``, "pf-oapp-anticipate"); used by
:class:`oapp_sumo.planning.anticipate.AnticipatingPlanner`.

Rules (each numbered rule is matched by a ``# rule N`` comment)
--------------------------------------------------------------
1. **Blind area of one occluder on one line.** Seen from the sensor ``S = (x_s, y_s)``, a
   point ``P = (x, y_L)`` on the line ``Y = y_L`` is hidden by the box
   ``[x0, x1] x [y0, y1]`` iff the segment S -> P meets the box. With
   ``t(y) = (y - y_s) / (y_L - y_s)`` the segment's parameter at height y, the segment is at
   ``x_s + (x - x_s) t`` there, so P is hidden iff for some y of the box's Y range within
   ``(y_s, y_L]`` (range ``[t_min, t_max]`` of t) ``x0 <= x_s + (x - x_s) t <= x1``. The
   union over t of those x is one interval (:func:`hidden_interval`)::

       x - x_s in [ (x0 - x_s) / t_max if x0 >= x_s else (x0 - x_s) / t_min,
                    (x1 - x_s) / t_min if x1 >= x_s else (x1 - x_s) / t_max ]

   (unbounded where ``t_min = 0``: the box spans the sensor's own Y).
2. **A whole car must fit.** The shadow of a convex box from a point is convex, so a phantom
   box ``[x, x + L] x [y_L - W/2, y_L + W/2]`` is hidden by one occluder iff
   ``[x, x + L]`` lies in the intersection of the hidden intervals of its two side lines.
   Only shadows of single occluders are used (a car hidden only by two together is missed).
3. **Lanes.** Phantoms ahead are placed in every lane other than the ego's within
   ``lanes_each_side`` lanes of it, one per occluder and lane, with its rear bumper at the
   nearest point of the hidden interval that is ahead of the ego's front bumper, and within
   ``range_m`` of the sensor (behind and beside the ego: rules 9-10).
4. **Nothing known is in its place or its way.** A phantom may not overlap a perceived
   vehicle, and its lane change towards the ego must not pass through one: where a perceived
   vehicle occupies the phantom's lane or a lane between it and the ego's within
   ``clearance_m`` of the phantom's extent along the road, the phantom moves forward to
   ``clearance_m`` beyond that vehicle's front, and is dropped if it is then no longer
   hidden (rule 2): such a car would be seen before it could cut in.
5. **Speed.** A phantom drives at the occluder's speed along the road (``speed_source =
   "occluder"``) or at the lane's speed limit (``"lane"``), never below 0.
6. **Speed bound.** A phantom may start an abrupt lane change towards the ego at any moment.
   Taken as the worst case, it is in the ego's lane at once, at its speed ``v_p``, with the
   bumper gap ``g`` it has now. With criterion ``"brake_min"`` the ego must be able to keep
   from hitting it by braking with ``b_min`` after the response time ``rho`` during which it
   does not accelerate (the phantom keeps its speed, as a car cutting in does)::

       (v - v_p) rho + (v - v_p)^2 / (2 b_min) <= g
       =>  v <= v_p + b_min (sqrt(rho^2 + 2 g / b_min) - rho)

   With criterion ``"rss"`` the ego must be RSS-safe w.r.t. it (the phantom braking with
   ``b_max``, the ego accelerating during rho): ``v <= max_safe_speed(g, v_p)`` of
   :func:`oapp_sumo.core.rss.max_safe_speed`, a much stricter bound at highway speeds.
   With ``"rss_response"`` the emergence must find the ego RSS-safe or needing at most
   ``b_min`` to become so within one planner step ``T`` (the RSS floor's response):
   ``v <= max_safe_speed(g, v_p) + b_min T``.
   Phantoms never exert a lateral force: they only bound the speed.
7. **Speed reference** (in :class:`oapp_sumo.planning.anticipate.AnticipatingPlanner`):
   ``v_ref <- min(v_ref_PF-OAPP, max(min_k v_ph,k, v - a_ph T))`` with ``a_ph`` =
   ``decel_mps2``: a phantom alone never asks for more than ``a_ph``.
8. **They vanish when the area is seen**: phantoms are recomputed from the perceived
   vehicles at every call and keep no memory (an area seen empty and hidden again is
   treated as if it had never been seen: conservative).
9. **Behind and beside the ego** (``behind_m > 0``). In the same lanes as rule 3, one
   phantom per occluder whose shadow (rule 2) holds a whole car with its front bumper at or
   behind the ego's front bumper: the most forward such car, front bumper at
   ``min(hi, ego front)``, moved *back* past a perceived vehicle in its place or way (rule
   4 mirrored: to ``clearance_m`` behind that vehicle's rear), dropped if it no longer fits
   the shadow or if its front is more than ``behind_m`` behind the ego's rear bumper. Its
   speed is rule 5's. Marked ``behind``.
10. **What the ego does about them.** A car that cuts in from behind or beside is, under RSS,
   the one at fault (the rear car must keep its distance; the car moving sideways into the
   other is to blame, :mod:`oapp_sumo.core.blame`), and the ego cannot answer it by braking
   (that only brings it alongside sooner, and a follower in the ego's lane is there too) or,
   here, by steering (no lateral force). What the ego can do is not be where it lands: a
   phantom behind, with its front bumper ``g_b`` behind the ego's rear bumper (negative:
   beside), that starts its change now at ``lateral_speed_mps`` ``v_lat`` needs
   ``t_lat = s_y / v_lat`` to close the side gap ``s_y`` (lane centre to the ego's centre,
   less both half widths), and it arrives behind the ego, where RSS asks *it* to keep the
   distance, iff ``(v_p - v) t_lat <= g_b``, i.e. ::

       v >= v_p - g_b / t_lat = v_p - g_b v_lat / s_y

   (:func:`cut_in_floor`, the largest over the phantoms behind and, by the same reasoning,
   over the perceived vehicles behind or beside the ego in those lanes and within
   ``behind_m``, at their measured speed: :func:`behind_mask`). Unlike rule 6's "in the
   ego's lane at once" this takes the lateral motion's time, since with an instantaneous
   change a phantom behind could only ever end up behind (never the ego's problem) or
   beside (never avoidable). The floor the phantoms ahead allow (rule 6 and the planner's
   deceleration limit) is raised to it, and never above what the ego would do without
   phantoms: rear phantoms can only undo a slow-down by phantoms ahead, never make the ego
   faster than PF-OAPP, so where PF-OAPP itself is slower than the floor (a leader in the
   ego's lane) no proper response is left to the ego (but see rule 12). ``rear_floor``
   (``"full"``) sets how far the floor reaches: ``"hold"`` takes it as ``min(v_bh, v)`` (it
   may hold the ego at its present speed against the phantoms ahead, never make it
   accelerate past their bound), ``"off"`` drops rule 10 (:class:`PhantomParams`). The
   planner's diagnostic ``phantom_rear_floor_mps`` is ``v_bh`` before that cap.
11. **No harder braking than the collision asks for** (``graded_response``). Where a
   perceived leader is RSS-unsafe (a car cutting in, an emergence), the RSS floor of PF-OAPP
   sets the speed reference to its safe speed at once, and the field's Eq. 9 brakes hard
   for a car close ahead (even one pulling away); the speed loop turns a step of the
   reference into braking at the vehicle's limit. RSS's proper response asks the rear car
   for at least ``b_min``; more is needed only where ``b_min`` would not stop the ego behind
   the leader braking at ``b_max``. The deceleration that does, the ego braking from now
   (no response time: the planner is already responding) and the leader at ``b_max`` from
   now, is ::

       a_need = v^2 / (2 (g + v_f^2 / (2 b_max)))

   (with ``a <= b_max`` the gap is smallest when the ego stops, so this is exact), and the
   speed reference asks for no more than ``a = clip(max_k a_need,k, b_min, b_max)``:
   ``v_ref >= v - a T`` (:func:`response_decel`), over the laterally unsafe leaders ahead
   and the end of a lane the ego must leave (a standing leader). An RSS-safe leader gives
   ``a_need <= b_min``, and the floor's braking with ``b_min`` while a leader violates RSS
   is kept: the RSS floor's speed is still the target, approached at ``a``.
12. **Escape forward from a cut-in in progress** (``escape_cut_ins``). A perceived car
   behind or beside the ego (front bumper at or behind the ego's, at most ``behind_m``
   behind its rear bumper, within ``lanes_each_side`` lanes, the ego's own included: a car
   half into it still cuts in) that moves towards it faster than RSS's lateral tolerance
   ``a_lat,max rho``, and is not yet a follower (behind the ego and overlapping it
   sideways), is cutting in now (:func:`cut_in_mask`). At its *measured* lateral speed
   ``v_y`` it reaches the ego's side after ``t = s_y / v_y``; at the start of its change it
   moves in slower than it soon will, so it may arrive as early as ``t_min = s_y /
   max(v_y, lateral_speed_mps)`` (the fastest plausible change, rule 10's ``v_lat``). It
   lands behind the ego with room to stop, braking with ``b_min`` as RSS expects of a rear
   car, ``c`` = ``clearance_m`` behind its rear bumper, iff its closing speed ``u = v_c -
   v`` satisfies ``g_b - c - u t >= u^2 / (2 b_min)``, i.e. iff ::

       v >= v_esc = v_c - b_min (sqrt(t^2 + 2 (g_b - c) / b_min) - t)

   (``inf`` where the root is imaginary: it cannot land behind; :func:`escape_floor`),
   taken as the larger for ``t`` and ``t_min`` (either arrival may ask more).
   Below ``v_esc`` braking only brings it alongside, or onto the ego's rear, sooner, and the
   RSS floor (or its proper response to a leader) keeps the ego from going faster. RSS's
   "avoid a crash if you can without causing another" allows the ego to exceed the RSS
   distance ahead as long as no collision can follow: while ``v_esc`` is above the speed
   reference, the reference is raised to it, by at most the acceleration limit per planner
   step, capped by the desired speed, the speed limit and the speed from which the ego,
   braking with ``b_max`` after one planner step ``T``, still stops behind each laterally
   unsafe leader braking with ``b_max``::

       v T + v^2 / (2 b_max) <= g + v_f^2 / (2 b_max)
       =>  v <= b_max (sqrt(T^2 + (2 g + v_f^2 / b_max) / b_max) - T)

   (:func:`escape_speed_limit`). A car much faster than the ego may instead pass it before
   it reaches the ego's side, and accelerating then brings the ego under it. Each answer is
   judged by the least longitudinal clearance between the boxes at the moment each car
   reaches the ego's side at the fastest plausible lateral speed, ``t_min``
   (:func:`cut_in_clearance`, the least over the cars cutting in; judged at the measured
   ``t``, a car starting its change looks far off and letting it pass safe until, steps
   later, neither answer is),
   under the car's reaction that is worst for that answer among keeping its speed and
   braking with any deceleration up to ``b_max`` (a car entering ahead of a braking ego may
   brake alongside it: SUMO's cars did, by up to 8 m/s^2): the ego escapes forward unless
   that may leave the boxes overlapping and letting the car pass, braking with ``b_min``,
   leaves more room under its worst reaction. A car that, braking, could end fully
   alongside the braking ego is thus never let pass (that is the least clearance there
   is); the rule does not guess which reaction the car will choose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from oapp_sumo.core import rss
from oapp_sumo.core.checks import finite, nonnegative, positive

__all__ = [
    "CRITERIA",
    "REAR_FLOORS",
    "PhantomParams",
    "Phantoms",
    "behind_mask",
    "brake_min_speed_bound",
    "cut_in_clearance",
    "cut_in_floor",
    "cut_in_mask",
    "escape_floor",
    "escape_speed_limit",
    "hidden_interval",
    "phantom_speed_bound",
    "place_phantoms",
    "rear_speed_floor",
    "response_decel",
]


CRITERIA = ("brake_min", "rss", "rss_response")
"""The speed-bound criteria of rule 6."""
REAR_FLOORS = ("full", "hold", "off")
"""How rule 10's floor acts on the phantoms' bound (``PhantomParams.rear_floor``)."""


@dataclass(frozen=True)
class PhantomParams:
    """Parameters of the phantom vehicles (module docstring, rules 2-6).

    Attributes:
        length_m, width_m: size of a phantom car [m].
        lanes_each_side: lanes on each side of the ego's in which phantoms are placed [-].
        range_m: largest distance of a phantom's rear bumper from the sensor along X [m].
        clearance_m: free gap a phantom needs to a perceived vehicle in the lanes it
            occupies or crosses [m].
        speed_source: "occluder" (the occluder's speed) or "lane" (the speed limit).
        criterion: "brake_min", "rss" or "rss_response" (rule 6).
        decel_mps2: the largest deceleration the speed bound alone asks of the ego [m/s^2]:
            the bound is approached at this rate (phantoms are hypothetical; an actual
            emergence is answered by the RSS floor and the field).
        sensor_ahead_m: the sensor's mounting point ahead of the ego's centre of gravity [m]
            (the scenario's ``sensor.mount_x_m``; the planner is not told it).
        behind_m: reach of the phantoms behind and beside the ego (rules 9-10): the largest
            distance of such a phantom's front bumper behind the ego's rear bumper [m];
            0 places none (the phantoms ahead only, as before rules 9-10).
        lateral_speed_mps: lateral speed of a phantom's lane change towards the ego in rule
            10 [m/s] (slower: a higher floor, since the car has longer to close the gap);
            rule 12 judges a car cutting in at no less than it (its earliest arrival).
        graded_response: rule 11: the RSS floor is approached at the deceleration that avoids
            the collision (at least ``b_min``, at most ``b_max``) instead of at once.
        escape_cut_ins: rule 12: a perceived car cutting in from behind or beside may make
            the ego accelerate past the RSS floor, as far as no collision ahead can follow.
        rear_floor: how rule 10's floor acts on the bound of the phantoms ahead: "full"
            (the floor as rule 10 states it: the ego may go as fast as it asks, up to the
            speed it would drive without phantoms), "hold" (the floor never above the
            ego's present speed: it may hold the ego at that speed against the phantoms
            ahead, never make it accelerate past their bound) or "off" (no rule 10; rules 9
            and 12 unchanged). A measured trade-off between RSS-unsafe emergences ahead
            and side swipes from behind (``docs/occlusion.md``).
    """

    length_m: float = 4.5
    width_m: float = 1.8
    lanes_each_side: int = 2
    range_m: float = 150.0
    clearance_m: float = 1.0
    speed_source: Literal["occluder", "lane"] = "occluder"
    criterion: Literal["brake_min", "rss", "rss_response"] = "rss_response"
    decel_mps2: float = 3.0
    sensor_ahead_m: float = 2.2
    behind_m: float = 50.0
    lateral_speed_mps: float = 3.5
    graded_response: bool = True
    escape_cut_ins: bool = True
    rear_floor: Literal["full", "hold", "off"] = "full"

    def __post_init__(self) -> None:
        for name in ("length_m", "width_m", "range_m", "decel_mps2", "lateral_speed_mps"):
            positive(f"PhantomParams.{name}", getattr(self, name))
        nonnegative("PhantomParams.clearance_m", self.clearance_m)
        nonnegative("PhantomParams.behind_m", self.behind_m)
        finite("PhantomParams.sensor_ahead_m", self.sensor_ahead_m)
        if not (isinstance(self.lanes_each_side, int) and self.lanes_each_side >= 1):
            raise ValueError(
                "PhantomParams.lanes_each_side must be an integer >= 1, "
                f"got {self.lanes_each_side!r}"
            )
        if self.speed_source not in ("occluder", "lane"):
            raise ValueError(
                "PhantomParams.speed_source must be 'occluder' or 'lane', "
                f"got {self.speed_source!r}"
            )
        if self.criterion not in CRITERIA:
            raise ValueError(
                "PhantomParams.criterion must be 'brake_min', 'rss' or 'rss_response', "
                f"got {self.criterion!r}"
            )
        if self.rear_floor not in REAR_FLOORS:
            raise ValueError(
                f"PhantomParams.rear_floor must be 'full', 'hold' or 'off', got {self.rear_floor!r}"
            )


class Phantoms(NamedTuple):
    """The phantoms of one instant, arrays of shape (K,) in the road frame."""

    rear_x_m: np.ndarray  # [m] rear bumper along the road
    y_m: np.ndarray  # [m] centre across the road (its lane's centre)
    speed_mps: np.ndarray  # [m/s] along the road
    lane: np.ndarray  # lane index (0 rightmost)
    occluder: np.ndarray  # index of the occluding perceived vehicle
    behind: np.ndarray  # bool: behind or beside the ego (rule 9), else ahead (rule 3)

    @staticmethod
    def empty() -> Phantoms:
        z = np.zeros(0)
        i = np.zeros(0, int)
        return Phantoms(z, z, z, i, i, np.zeros(0, bool))

    def __len__(self) -> int:  # type: ignore[override]
        return len(self.rear_x_m)


def hidden_interval(
    sensor_x_m: float,
    sensor_y_m: float,
    box_x_m: tuple[float, float],
    box_y_m: tuple[float, float],
    line_y_m: float,
) -> tuple[float, float] | None:
    """The X interval [m] of the line ``Y = line_y_m`` hidden by one axis-aligned box (rule 1).

    ``box_x_m = (x0, x1)`` and ``box_y_m = (y0, y1)`` are the box's extents [m] (x0 < x1,
    y0 < y1). None if the box hides no part of the line (it lies on the far side of the line
    or behind the sensor's Y). Ends may be infinite. The part of the line inside the box
    counts as hidden too (rule 4 keeps phantoms out of it).
    """
    xs, ys, yl = finite("sensor_x_m", sensor_x_m), finite("sensor_y_m", sensor_y_m), line_y_m
    x0, x1 = box_x_m
    y0, y1 = box_y_m
    if yl == ys:
        return None
    lo_y, hi_y = (ys, yl) if yl > ys else (yl, ys)
    a, b = max(y0, lo_y), min(y1, hi_y)
    if a > b:
        return None
    t_a, t_b = (a - ys) / (yl - ys), (b - ys) / (yl - ys)
    t_min, t_max = (t_a, t_b) if t_a <= t_b else (t_b, t_a)
    t_min = max(t_min, 0.0)
    if t_max <= 0.0:
        return None

    def div(num: float, t: float) -> float:
        if t > 0.0:
            return num / t
        return math.inf if num > 0 else (-math.inf if num < 0 else 0.0)

    lo = div(x0 - xs, t_max) if x0 >= xs else div(x0 - xs, t_min)
    hi = div(x1 - xs, t_min) if x1 >= xs else div(x1 - xs, t_max)
    return xs + lo, xs + hi


def place_phantoms(
    sensor_x_m: float,
    sensor_y_m: float,
    ego_front_x_m: float,
    ego_lane: int,
    lane_centers_y_m: np.ndarray,
    ob_x_m: np.ndarray,
    ob_y_m: np.ndarray,
    ob_vx_mps: np.ndarray,
    ob_length_m: np.ndarray,
    ob_width_m: np.ndarray,
    params: PhantomParams,
    speed_limit_mps: float,
    ego_rear_x_m: float | None = None,
) -> Phantoms:
    """Phantoms in the shadows of the perceived vehicles (centres, road frame), rules 1-5
    and 8.

    ``lane_centers_y_m`` are the lane centres right to left [m], ``ego_lane`` the ego's lane
    index, ``ego_front_x_m`` and ``ego_rear_x_m`` its bumpers along the road [m]; without
    ``ego_rear_x_m`` no phantoms behind the ego are placed (rule 9).
    """
    lanes = np.asarray(lane_centers_y_m, float)
    ox, oy = np.asarray(ob_x_m, float), np.asarray(ob_y_m, float)
    ol, ow = np.asarray(ob_length_m, float), np.asarray(ob_width_m, float)
    ovx = np.asarray(ob_vx_mps, float)
    bx0, bx1 = ox - 0.5 * ol, ox + 0.5 * ol
    by0, by1 = oy - 0.5 * ow, oy + 0.5 * ow
    length, half_w, c = params.length_m, 0.5 * params.width_m, params.clearance_m
    behind = ego_rear_x_m is not None and params.behind_m > 0.0  # rule 9
    rear_limit = (ego_rear_x_m - params.behind_m) if ego_rear_x_m is not None else math.inf
    out: list[tuple[float, float, float, int, int, bool]] = []
    for lane in range(len(lanes)):
        if lane == ego_lane or abs(lane - ego_lane) > params.lanes_each_side:  # rule 3
            continue
        yl = float(lanes[lane])
        between = lanes[min(lane, ego_lane) : max(lane, ego_lane) + 1]
        crossed = between[between != lanes[ego_lane]]  # its own lane and those in between
        # rule 4: the vehicles in the lanes the phantom occupies or crosses
        in_way = np.zeros(len(ox), bool)
        for y in crossed:
            in_way |= (by0 <= y + half_w) & (by1 >= y - half_w)
        for k in range(len(ox)):
            sides = [
                hidden_interval(sensor_x_m, sensor_y_m, (bx0[k], bx1[k]), (by0[k], by1[k]), y)
                for y in (yl - half_w, yl + half_w)
            ]
            if sides[0] is None or sides[1] is None:
                continue
            lo = max(sides[0][0], sides[1][0])  # rule 2
            hi = min(sides[0][1], sides[1][1])
            v = ovx[k] if params.speed_source == "occluder" else speed_limit_mps  # rule 5
            v = max(float(v), 0.0)
            if behind:  # rule 9: the most forward car of the shadow not ahead of the ego
                xf = min(hi, ego_front_x_m)
                for _ in range(len(ox) + 1):  # rule 4 mirrored: move back past them
                    hit = in_way & (bx0 - c < xf) & (bx1 + c > xf - length)
                    if not hit.any():
                        break
                    xf = float(np.min(bx0[hit])) - c
                else:
                    xf = -math.inf
                if xf - length >= lo and xf >= rear_limit:
                    out.append((xf - length, yl, v, lane, k, True))
            x = max(lo, ego_front_x_m)  # rule 3: ahead of the ego
            for _ in range(len(ox) + 1):  # rule 4: move past what is in its place or way
                hit = in_way & (bx0 - c < x + length) & (bx1 + c > x)
                if not hit.any():
                    break
                x = float(np.max(bx1[hit])) + c
            else:
                continue
            if x + length > hi or x - sensor_x_m > params.range_m:  # rules 2, 3
                continue
            out.append((x, yl, v, lane, k, False))
    if not out:
        return Phantoms.empty()
    # one per lane and occluder; several occluders may give the same lane several phantoms
    arr = list(zip(*out, strict=True))
    return Phantoms(
        np.array(arr[0], float),
        np.array(arr[1], float),
        np.array(arr[2], float),
        np.array(arr[3], int),
        np.array(arr[4], int),
        np.array(arr[5], bool),
    )


def cut_in_floor(
    front_x_m: np.ndarray,
    y_m: np.ndarray,
    width_m: np.ndarray,
    speed_mps: np.ndarray,
    ego_rear_x_m: float,
    ego_y_m: float,
    ego_width_m: float,
    lateral_speed_mps: float,
) -> float | None:
    """Rule 10: the speed [m/s] below which the phantoms ahead may not slow the ego, the
    largest ``v - g_b v_lat / s_y`` over cars behind or beside it (arrays (K,): front bumper
    along the road, centre across it, width [m], speed along it [m/s]; ``g_b`` [m] the
    ego's rear bumper minus the car's front, ``s_y`` [m] the side gap, ``v_lat`` [m/s]);
    None for K = 0. A car already overlapping the ego sideways (``s_y <= 0``) gives ``v``
    behind the ego and ``inf`` beside it."""
    fx = np.asarray(front_x_m, float)
    if not len(fx):
        return None
    g_b = ego_rear_x_m - fx
    s_y = np.abs(np.asarray(y_m, float) - ego_y_m) - 0.5 * (
        np.asarray(width_m, float) + ego_width_m
    )
    v = np.asarray(speed_mps, float)
    open_side = s_y > 0.0
    floor = np.where(
        open_side,
        v - g_b * lateral_speed_mps / np.where(open_side, s_y, 1.0),
        np.where(g_b >= 0.0, v, math.inf),
    )
    return float(np.max(floor))


def rear_speed_floor(
    phantoms: Phantoms,
    ego_rear_x_m: float,
    ego_y_m: float,
    ego_width_m: float,
    params: PhantomParams,
) -> float | None:
    """Rule 10 over the phantoms behind or beside the ego (:func:`cut_in_floor`, phantoms of
    ``params.length_m`` x ``params.width_m``, ``v_lat = params.lateral_speed_mps``) [m/s];
    None without such a phantom."""
    k = phantoms.behind
    return cut_in_floor(
        phantoms.rear_x_m[k] + params.length_m,
        phantoms.y_m[k],
        np.full(int(np.count_nonzero(k)), params.width_m),
        phantoms.speed_mps[k],
        ego_rear_x_m,
        ego_y_m,
        ego_width_m,
        params.lateral_speed_mps,
    )


def behind_mask(
    front_x_m: np.ndarray,
    lane: np.ndarray,
    ego_front_x_m: float,
    ego_rear_x_m: float,
    ego_lane: int,
    params: PhantomParams,
) -> np.ndarray:
    """Rule 10: (N,) bool, the perceived vehicles (front bumpers [m], lane indices) behind or
    beside the ego in the lanes of rule 3 (not the ego's, within ``lanes_each_side``): front
    bumper at or behind the ego's front and at most ``behind_m`` behind its rear bumper;
    none for ``behind_m = 0``."""
    fx = np.asarray(front_x_m, float)
    ln = np.asarray(lane, int)
    if params.behind_m <= 0.0:
        return np.zeros(len(fx), bool)
    side = (ln != ego_lane) & (np.abs(ln - ego_lane) <= params.lanes_each_side)
    return side & (fx <= ego_front_x_m) & (fx >= ego_rear_x_m - params.behind_m)


def escape_floor(
    front_x_m: np.ndarray,
    side_gap_m: np.ndarray,
    speed_mps: np.ndarray,
    towards_mps: np.ndarray,
    ego_rear_x_m: float,
    clearance_m: float,
    params: rss.RSSParams = rss.DEFAULT_RSS_PARAMS,
) -> float | None:
    """Rule 12: the largest ``v_esc`` [m/s] over cars cutting in (arrays (K,): front bumper
    along the road [m], side gap to the ego [m], speed along the road and lateral speed
    towards the ego [m/s]): the ego speed at which each lands behind it with room to stop
    (braking ``b_min``) ``clearance_m`` [m] behind its rear bumper; ``inf`` where it cannot,
    None for K = 0."""
    fx = np.asarray(front_x_m, float)
    if not len(fx):
        return None
    b = params.brake_min_mps2
    t = np.maximum(np.asarray(side_gap_m, float), 0.0) / np.maximum(
        np.asarray(towards_mps, float), 1e-9
    )
    room = ego_rear_x_m - fx - clearance_m
    disc = t * t + 2.0 * room / b
    ok = disc >= 0.0
    u = b * (np.sqrt(np.where(ok, disc, 0.0)) - t)
    v = np.where(ok, np.asarray(speed_mps, float) - u, math.inf)
    return float(np.max(v))


def _travel_m(v_mps: np.ndarray | float, a_mps2: float, t_s: np.ndarray) -> np.ndarray:
    """Distance [m] driven in ``t_s`` [s] from ``v_mps`` [m/s] at constant ``a_mps2``
    [m/s^2], stopping (not reversing) where braking reaches 0."""
    v = np.asarray(v_mps, float)
    if a_mps2 < 0.0:
        stop = v / -a_mps2
        return np.where(t_s < stop, v * t_s + 0.5 * a_mps2 * t_s * t_s, v * stop * 0.5)
    return v * t_s + 0.5 * a_mps2 * t_s * t_s


def cut_in_clearance(
    front_x_m: np.ndarray,
    length_m: np.ndarray,
    side_gap_m: np.ndarray,
    speed_mps: np.ndarray,
    towards_mps: np.ndarray,
    ego_rear_x_m: float,
    ego_length_m: float,
    ego_speed_mps: float,
    ego_accel_mps2: float,
    car_decel_max_mps2: float = 0.0,
) -> float:
    """Rule 12: the least longitudinal clearance [m] between the ego's box and each car
    cutting in (arrays (K,): front bumper, length [m], side gap [m], speed along the road
    and towards the ego [m/s]) when the car reaches the ego's side (``t = s_y / v_y``), the
    ego at constant ``ego_accel_mps2`` [m/s^2] from ``ego_speed_mps``, the car keeping its
    speed or braking with any deceleration up to ``car_decel_max_mps2`` [m/s^2] (the worst
    of them; both stop rather than reverse). With ``p`` the car's front minus the ego's
    rear then, the clearance is ``max(-p, p - L_c - L_e)`` (negative: the boxes overlap
    along the road); ``p`` grows with the car's acceleration, so over the range of its
    braking the least is at an end, or ``-(L_c + L_e) / 2`` (fully alongside) where the
    range passes ``p = (L_c + L_e) / 2``. ``inf`` for K = 0."""
    fx = np.asarray(front_x_m, float)
    if not len(fx):
        return math.inf
    t = np.maximum(np.asarray(side_gap_m, float), 0.0) / np.maximum(
        np.asarray(towards_mps, float), 1e-9
    )
    v_c = np.maximum(np.asarray(speed_mps, float), 0.0)
    base = fx - ego_rear_x_m - _travel_m(max(ego_speed_mps, 0.0), ego_accel_mps2, t)
    p_hi = base + _travel_m(v_c, 0.0, t)  # the car keeps its speed
    p_lo = base + _travel_m(v_c, -abs(car_decel_max_mps2), t)  # it brakes hardest
    both = np.asarray(length_m, float) + ego_length_m
    alongside = (p_lo <= 0.5 * both) & (p_hi >= 0.5 * both)
    ends = np.minimum(np.maximum(-p_lo, p_lo - both), np.maximum(-p_hi, p_hi - both))
    return float(np.min(np.where(alongside, -0.5 * both, ends)))


def cut_in_mask(
    front_x_m: np.ndarray,
    side_gap_m: np.ndarray,
    lane: np.ndarray,
    towards_mps: np.ndarray,
    ego_front_x_m: float,
    ego_rear_x_m: float,
    ego_lane: int,
    params: PhantomParams,
    tolerance_mps: float,
) -> np.ndarray:
    """Rule 12: (N,) bool, the perceived vehicles (front bumpers [m], side gaps to the ego
    [m], lane indices, lateral speed towards the ego [m/s]) cutting in from behind or
    beside: front bumper at or behind the ego's front and at most ``behind_m`` behind its
    rear bumper, within ``lanes_each_side`` lanes of the ego's (its own included), moving
    towards it faster than ``tolerance_mps``, and not yet a follower (a car behind the ego's
    rear bumper that overlaps it sideways, side gap <= 0, keeps its own distance under RSS);
    none for ``behind_m = 0``."""
    fx = np.asarray(front_x_m, float)
    if params.behind_m <= 0.0:
        return np.zeros(len(fx), bool)
    near = np.abs(np.asarray(lane, int) - ego_lane) <= params.lanes_each_side
    follower = (np.asarray(side_gap_m, float) <= 0.0) & (fx <= ego_rear_x_m)
    return (
        near
        & ~follower
        & (fx <= ego_front_x_m)
        & (fx >= ego_rear_x_m - params.behind_m)
        & (np.asarray(towards_mps, float) > tolerance_mps)
    )


def brake_min_speed_bound(gap_m, v_phantom_mps, params: rss.RSSParams = rss.DEFAULT_RSS_PARAMS):
    """Rule 6, "brake_min": ``v_p + b_min (sqrt(rho^2 + 2 g / b_min) - rho)`` [m/s].

    ``gap_m`` [m] is floored at 0 (then the ego may not be faster than the phantom).
    Scalars give a float, arrays an array.
    """
    g = np.maximum(finite("gap_m", gap_m, array=True), 0.0)
    vp = nonnegative("v_phantom_mps", v_phantom_mps, array=True)
    rho, b = params.response_time_s, params.brake_min_mps2
    v = vp + b * (np.sqrt(rho * rho + 2.0 * g / b) - rho)
    return float(v) if np.ndim(v) == 0 else v


def phantom_speed_bound(
    gap_m,
    v_phantom_mps,
    criterion: str,
    params: rss.RSSParams = rss.DEFAULT_RSS_PARAMS,
    step_s: float = 0.5,
):
    """Rule 6: the largest ego speed [m/s] each phantom allows (``criterion`` as in
    :class:`PhantomParams`; ``step_s`` [s] is the planner step T of ``"rss_response"``)."""
    if criterion in ("rss", "rss_response"):
        v = rss.max_safe_speed(np.maximum(gap_m, 0.0), v_phantom_mps, params)
        if criterion == "rss_response":
            v = v + params.brake_min_mps2 * positive("step_s", step_s)
        return v
    return brake_min_speed_bound(gap_m, v_phantom_mps, params)


def response_decel(
    v_mps: float,
    gap_m: np.ndarray,
    v_front_mps: np.ndarray,
    params: rss.RSSParams = rss.DEFAULT_RSS_PARAMS,
) -> float:
    """Rule 11: the deceleration [m/s^2] with which the ego approaches the RSS floor,
    ``clip(max_k v^2 / (2 (g_k + v_f,k^2 / (2 b_max))), b_min, b_max)`` over the leaders
    (bumper gaps ``gap_m`` [m], floored at 0, speeds ``v_front_mps`` [m/s]); ``b_min`` for
    none."""
    g = np.maximum(np.asarray(gap_m, float), 0.0)
    vf = np.maximum(np.asarray(v_front_mps, float), 0.0)
    b_min, b_max = params.brake_min_mps2, params.brake_max_mps2
    if not len(g):
        return b_min
    v = max(float(v_mps), 0.0)
    room = float(np.min(g + vf * vf / (2.0 * b_max)))  # the largest need has the least room
    if v == 0.0:
        return b_min
    need = v * v / (2.0 * room) if room > 0.0 else math.inf
    return min(max(need, b_min), b_max)


def escape_speed_limit(
    gap_m,
    v_front_mps,
    step_s: float,
    params: rss.RSSParams = rss.DEFAULT_RSS_PARAMS,
):
    """Rule 12: the largest ego speed [m/s] from which, braking with ``b_max`` after
    ``step_s`` [s], it stops behind a leader ``gap_m`` [m] ahead (floored at 0) at
    ``v_front_mps`` [m/s] that brakes with ``b_max``:
    ``b_max (sqrt(T^2 + (2 g + v_f^2 / b_max) / b_max) - T)``. Scalars give a float."""
    g = np.maximum(finite("gap_m", gap_m, array=True), 0.0)
    vf = nonnegative("v_front_mps", v_front_mps, array=True)
    t = nonnegative("step_s", step_s)
    b = params.brake_max_mps2
    v = b * (np.sqrt(t * t + (2.0 * g + vf * vf / b) / b) - t)
    return float(v) if np.ndim(v) == 0 else v
