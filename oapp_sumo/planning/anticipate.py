"""``pf-oapp-anticipate``: PF-OAPP that also reasons about what may hide in the blind area.

Our extension, not in the paper (``docs/equations.md``, "pf-oapp-anticipate"). PF-OAPP
reacts when an obstacle emerges; this planner also places *phantom* vehicles in the blind
area (:mod:`oapp_sumo.core.phantom`): in each lane near the ego that a blind area intersects,
a car at the area's nearest boundary, at the occluder's (or the lane's) speed, that may start
an abrupt lane change towards the ego at any moment. Phantoms exert **no force**, so the path
is PF-OAPP's (the point of PF-OAPP is no sway); they only bound the speed reference so that
such an emergence would leave the ego needing at most ``rss.brake_min_mps2`` to avoid it
(``phantoms.criterion: brake_min``), find it RSS-safe (``rss``), or RSS-safe within one
step of braking at ``brake_min`` (``rss_response``)::

    v_ref = min(v_ref_PF-OAPP, max(v_phantom, v - a_ph T))

with ``v_phantom`` the smallest bound over the phantoms ahead (rule 6 of the core module),
``v`` the ego's speed, ``T`` the planner step (``speed.sample_time_s``) and ``a_ph``
(``phantoms.decel_mps2``) the largest deceleration a phantom alone asks for. Phantoms in the
shadows behind and beside the ego (rules 9-10), and the perceived cars there, raise that
floor to ``v_behind = max_k (v_k - g_b,k v_lat / s_y,k)``, the speed at which such a car that
cuts in now lands behind the ego (``max(v_phantom, v - a_ph T, v_behind)``): the phantoms
ahead may not slow the ego into the path of a car that may cut in from beside it (which
braking cannot avoid); as the ``min`` keeps ``v_ref_PF-OAPP``, they never make the ego faster
than PF-OAPP. Phantoms vanish
as soon as the area is seen (they are recomputed at every step from the perceived vehicles).
Two answers to real cars (rules 11-12 of the core module): the reference never asks for more
braking than ``clip(max_k v^2 / (2 (g_k + v_f,k^2 / (2 b_max))), b_min, b_max)`` over the
laterally unsafe leaders (``phantoms.graded_response``), and a car seen cutting in from
behind or beside is escaped forward, past PF-OAPP's reference up to the speed from which
``b_max`` still stops the ego behind its leader, or, where escaping may end overlapping it
and letting it pass leaves more room, let pass with ``b_min``; each answer judged under the
car's worst reaction, keeping its speed or braking with up to ``b_max``, when the car
reaches the ego's side at no less than ``phantoms.lateral_speed_mps`` (a car starting its
change moves in slower than it soon will; ``phantoms.escape_cut_ins``). Everything else
(field, weights, RSS floor's target, path) is PF-OAPP's, with the same parameters.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from oapp_sumo.core import phantom, potential, rss
from oapp_sumo.core.blame import lateral_tolerance_mps
from oapp_sumo.core.phantom import PhantomParams, Phantoms
from oapp_sumo.planning.planner import (
    PFPlanner,
    PFPlannerConfig,
    PlannerInput,
    PlannerOutput,
)


class AnticipatingPlanner(PFPlanner):
    """PF-OAPP plus the phantom speed bound (module docstring)."""

    def __init__(
        self, config: PFPlannerConfig | None = None, phantoms: PhantomParams | None = None
    ) -> None:
        super().__init__(config or PFPlannerConfig(name="pf-oapp-anticipate"))
        self.phantom_params = phantoms or PhantomParams()
        self._phantoms = Phantoms.empty()
        self._bound_mps: float | None = None
        self._rear_floor_mps: float | None = None
        self._escape_mps: float | None = None

    def reset(self) -> None:
        super().reset()
        self._phantoms = Phantoms.empty()
        self._bound_mps = None
        self._rear_floor_mps = None
        self._escape_mps = None

    def phantoms(self, inp: PlannerInput) -> Phantoms:
        """The phantoms of this input (road frame), rules 1-5 of :mod:`oapp_sumo.core.phantom`."""
        ego, ob, pp = inp.ego, inp.obstacles, self.phantom_params
        if not len(ob):
            return Phantoms.empty()
        return phantom.place_phantoms(
            ego.x_m + pp.sensor_ahead_m,
            ego.y_m,
            ego.x_m + 0.5 * ego.length_m,
            inp.road.lane_index(ego.y_m),
            inp.road.lane_centers_y_m,
            ob.x_m,
            ob.y_m,
            np.maximum(ob.vx_mps, 0.0),
            ob.length_m,
            ob.width_m,
            pp,
            inp.road.speed_limit_mps,
            ego_rear_x_m=ego.x_m - 0.5 * ego.length_m,
        )

    def _speed_ref(
        self, f: potential.NetForce, inp: PlannerInput, state: rss.RSSState | None
    ) -> tuple[float, float]:
        v_ref, a_des = super()._speed_ref(f, inp, state)
        if self.phantom_params.graded_response:  # rule 11: no harder braking than needed
            graded = self._graded(v_ref, inp, state)
            if graded > v_ref:
                v_ref = graded
                a_des = max(a_des, (graded - inp.ego.speed_mps) / self.config.speed.sample_time_s)
        ph = self.phantoms(inp)
        self._phantoms = ph
        self._bound_mps = None
        ego, cfg, pp = inp.ego, self.config, self.phantom_params
        front_x = ego.x_m + 0.5 * ego.length_m
        self._rear_floor_mps = self._rear_floor(ph, inp)  # rule 10
        ahead = ~ph.behind
        if not ahead.any():
            return self._escaped(v_ref, a_des, inp, state)
        gaps = ph.rear_x_m[ahead] - front_x
        t_s = cfg.speed.sample_time_s
        bounds = phantom.phantom_speed_bound(gaps, ph.speed_mps[ahead], pp.criterion, cfg.rss, t_s)
        bound = float(np.min(bounds))
        self._bound_mps = bound
        floor = max(bound, ego.speed_mps - pp.decel_mps2 * t_s)  # rule 7
        if self._rear_floor_mps is not None:  # rule 10: not slower than what may hide beside
            rear = self._rear_floor_mps
            if pp.rear_floor == "hold":  # keep the ego from slowing, never speed it up
                rear = min(rear, ego.speed_mps)
            floor = max(floor, rear)
        if floor < v_ref:
            v_ref = floor
            a_des = min(a_des, (floor - ego.speed_mps) / t_s)
        return self._escaped(v_ref, a_des, inp, state)

    def _rear_floor(self, ph: Phantoms, inp: PlannerInput) -> float | None:
        """Rule 10's floor [m/s] over the phantoms behind and the perceived cars behind or
        beside the ego; None without either, or with ``rear_floor = "off"``."""
        ego, ob, pp = inp.ego, inp.obstacles, self.phantom_params
        if pp.rear_floor == "off":
            return None
        rear_x, front_x = ego.x_m - 0.5 * ego.length_m, ego.x_m + 0.5 * ego.length_m
        floor = phantom.rear_speed_floor(ph, rear_x, ego.y_m, ego.width_m, pp)
        if len(ob):
            ob_front = ob.x_m + 0.5 * ob.length_m
            lanes = inp.road.lane_indices(ob.y_m)
            near = phantom.behind_mask(
                ob_front, lanes, front_x, rear_x, inp.road.lane_index(ego.y_m), pp
            )
            seen = phantom.cut_in_floor(
                ob_front[near],
                ob.y_m[near],
                ob.width_m[near],
                np.maximum(ob.vx_mps[near], 0.0),
                rear_x,
                ego.y_m,
                ego.width_m,
                pp.lateral_speed_mps,
            )
            if seen is not None:
                floor = max(seen, floor or -math.inf)
        return floor

    def _escaped(
        self,
        v_ref: float,
        a_des: float,
        inp: PlannerInput,
        state: rss.RSSState | None,
    ) -> tuple[float, float]:
        """(v_ref, a_des) after rule 12 (:meth:`_escape`)."""
        v = self._escape(v_ref, inp, state)
        a = (v - inp.ego.speed_mps) / self.config.speed.sample_time_s
        if v > v_ref:
            return v, max(a_des, a)
        if v < v_ref:
            return v, min(a_des, a)
        return v_ref, a_des

    def _graded(self, v_ref: float, inp: PlannerInput, state: rss.RSSState | None) -> float:
        """Rule 11 of :mod:`oapp_sumo.core.phantom` (``graded_response``): the speed
        reference [m/s] never asks for more braking than
        :func:`~oapp_sumo.core.phantom.response_decel` over the laterally unsafe leaders
        ahead (and the end of a lane the ego must leave, a standing leader)."""
        ego, ob, cfg = inp.ego, inp.obstacles, self.config
        gaps: list[np.ndarray] = []
        speeds: list[np.ndarray] = []
        if state is not None and len(ob):
            leaders = (np.asarray(ob.x_m) > ego.x_m) & np.asarray(state.lat_unsafe, bool)
            gaps.append(np.asarray(state.gap_x_m, float)[leaders])
            speeds.append(np.maximum(np.asarray(ob.vx_mps, float)[leaders], 0.0))
        if inp.lane_end_m is not None:
            gaps.append(np.array([inp.lane_end_m - 0.5 * ego.length_m]))
            speeds.append(np.zeros(1))
        g = np.concatenate(gaps) if gaps else np.zeros(0)
        vf = np.concatenate(speeds) if speeds else np.zeros(0)
        a = phantom.response_decel(ego.speed_mps, g, vf, cfg.rss)
        return max(v_ref, ego.speed_mps - a * cfg.speed.sample_time_s)

    def _escape(self, v_ref: float, inp: PlannerInput, state: rss.RSSState | None) -> float:
        """Rule 12 (``escape_cut_ins``): the speed reference [m/s] raised towards the floor
        of the perceived cars that cut in from behind or beside now."""
        ego, ob, cfg, pp = inp.ego, inp.obstacles, self.config, self.phantom_params
        self._escape_mps = None
        if not pp.escape_cut_ins or not len(ob):
            return v_ref
        rear_x, front_x = ego.x_m - 0.5 * ego.length_m, ego.x_m + 0.5 * ego.length_m
        ob_front = ob.x_m + 0.5 * ob.length_m
        towards = -np.sign(np.asarray(ob.y_m) - ego.y_m) * np.asarray(ob.vy_mps)
        side_gap = np.abs(np.asarray(ob.y_m) - ego.y_m) - 0.5 * (ob.width_m + ego.width_m)
        moving = phantom.cut_in_mask(
            ob_front,
            side_gap,
            inp.road.lane_indices(ob.y_m),
            towards,
            front_x,
            rear_x,
            inp.road.lane_index(ego.y_m),
            pp,
            lateral_tolerance_mps(cfg.rss),
        )
        if not moving.any():
            return v_ref
        # a car starting its change moves in slower than it soon will: its earliest
        # arrival is at the fastest plausible lateral speed (rule 10's v_lat); v_esc is the
        # larger for either arrival, the two answers are judged at the earliest
        fast = np.maximum(towards[moving], pp.lateral_speed_mps)
        floors = [
            phantom.escape_floor(
                ob_front[moving],
                side_gap[moving],
                np.maximum(ob.vx_mps[moving], 0.0),
                v_y,
                rear_x,
                pp.clearance_m,
                cfg.rss,
            )
            for v_y in (towards[moving], fast)
        ]
        floor = None if floors[0] is None else max(floors[0], floors[1])
        if floor is None or floor <= v_ref:
            return v_ref
        t_s = cfg.speed.sample_time_s
        limit = min(
            floor,
            inp.desired_speed_mps if inp.desired_speed_mps is not None else math.inf,
            inp.road.speed_limit_mps,
            ego.speed_mps + cfg.speed.accel_max_mps2 * t_s,
        )
        if state is not None and len(ob):
            leaders = (np.asarray(ob.x_m) > ego.x_m) & np.asarray(state.lat_unsafe, bool)
            if leaders.any():
                lim = phantom.escape_speed_limit(
                    np.asarray(state.gap_x_m)[leaders],
                    np.maximum(np.asarray(ob.vx_mps)[leaders], 0.0),
                    t_s,
                    cfg.rss,
                )
                limit = min(limit, float(np.min(lim)))
        # rule 12: escape forward, or let it pass, each judged under the car's worst
        # reaction, keeping its speed or braking with up to b_max (alongside the ego):
        # forward unless that can end alongside and letting it pass leaves more room
        args = (
            ob_front[moving],
            ob.length_m[moving],
            side_gap[moving],
            np.maximum(ob.vx_mps[moving], 0.0),
            fast,
            rear_x,
            ego.length_m,
            ego.speed_mps,
        )
        b_min, b_max = cfg.rss.brake_min_mps2, cfg.rss.brake_max_mps2
        forward = phantom.cut_in_clearance(*args, (limit - ego.speed_mps) / t_s, b_max)
        let_pass = phantom.cut_in_clearance(*args, -b_min, b_max)
        if forward < 0.0 and let_pass > forward:
            self._escape_mps = min(v_ref, ego.speed_mps - b_min * t_s)
            return self._escape_mps
        self._escape_mps = limit
        return max(v_ref, limit)

    def plan(self, inp: PlannerInput) -> PlannerOutput:
        out = super().plan(inp)
        extra = {
            **out.diagnostics.extra,
            "phantoms": len(self._phantoms),
            "phantom_speed_bound_mps": self._bound_mps,
            "phantoms_behind": int(np.count_nonzero(self._phantoms.behind)),
            "phantom_rear_floor_mps": self._rear_floor_mps,
            "escape_speed_mps": self._escape_mps,
        }
        return dataclasses.replace(
            out, diagnostics=dataclasses.replace(out.diagnostics, extra=extra)
        )


def pf_oapp_anticipate(phantoms: PhantomParams | None = None, **overrides) -> AnticipatingPlanner:
    """pf-oapp-anticipate with PF-OAPP's switches (and the given config overrides)."""
    return AnticipatingPlanner(
        PFPlannerConfig(
            name="pf-oapp-anticipate", speed_mode="field", occlusion_aware=True, **overrides
        ),
        phantoms,
    )
