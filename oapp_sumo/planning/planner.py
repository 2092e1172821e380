"""The planner interface and the three potential-field planners (PF-CS, PF-SP, PF-OAPP).

A planner receives a frozen :class:`PlannerInput` -- what the ego perceives at one instant, in
the road frame (X along the road, Y positive to the left, metres; yaw relative to the road
direction, radians counter-clockwise; positions are vehicle *centres*) -- and returns a
:class:`PlannerOutput`: a local path over a horizon, a speed reference and diagnostics.

The three planners of the paper are one class, :class:`PFPlanner`, with two switches, so the
comparison is fair by construction (same field, same RSS, same path generation):

========  ===================  ======================
planner   speed reference      occlusion awareness
========  ===================  ======================
PF-CS     held constant        off
PF-SP     Eqs. 9-10            off
PF-OAPP   Eqs. 9-10            on (Eqs. 7-8 weights)
========  ===================  ======================

A user's own planner subclasses :class:`Planner` and implements :meth:`Planner.plan`.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from oapp_sumo.core import oapp, potential, rss
from oapp_sumo.core.blame import lateral_tolerance_mps
from oapp_sumo.core.perception import Label
from oapp_sumo.core.potential import (
    FieldParams,
    FieldState,
    Obstacles,
    RoadCorridor,
    RoadGeometry,
)

FloatArray = potential.FloatArray


@dataclass(frozen=True)
class EgoState:
    """The ego in the road frame; reference point: centre of gravity (CoG).

    Attributes:
        x_m, y_m: CoG position along / across the road [m].
        yaw_rad: heading relative to the road direction [rad, counter-clockwise].
        speed_mps: longitudinal (body x) speed [m/s].
        vy_mps: lateral (body y) speed [m/s].
        yaw_rate_rps: yaw rate [rad/s].
        length_m, width_m: body dimensions [m].
    """

    x_m: float
    y_m: float
    yaw_rad: float
    speed_mps: float
    vy_mps: float = 0.0
    yaw_rate_rps: float = 0.0
    length_m: float = 4.5
    width_m: float = 1.8

    @property
    def road_vx_mps(self) -> float:
        """Velocity component along the road [m/s]."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return max(self.speed_mps * c - self.vy_mps * s, 0.0)

    @property
    def road_vy_mps(self) -> float:
        """Velocity component across the road, positive to the left [m/s]."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return self.speed_mps * s + self.vy_mps * c


@dataclass(frozen=True)
class PerceivedObstacles:
    """Obstacles the ego perceives, in the road frame, as arrays of shape (N,).

    Only obstacles the sensor sees (label VISIBLE or EMERGED) are passed to a planner: an
    occluded vehicle is unknown to the ego.

    Attributes:
        ids: vehicle ids.
        x_m, y_m: centre position [m].
        vx_mps, vy_mps: velocity along / across the road [m/s].
        length_m, width_m: dimensions [m].
        labels: :class:`oapp_sumo.core.perception.Label` values (int8).
    """

    ids: tuple[str, ...]
    x_m: FloatArray
    y_m: FloatArray
    vx_mps: FloatArray
    vy_mps: FloatArray
    length_m: FloatArray
    width_m: FloatArray
    labels: np.ndarray
    #: (ego key, params, state) of :meth:`with_rss`; not an argument, so that a copy made with
    #: ``dataclasses.replace`` (other arrays, perhaps) starts without it
    _rss: tuple[tuple[float, ...], rss.RSSParams, rss.RSSState] | None = dataclasses.field(
        default=None, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        n = len(self.ids)
        for name in ("x_m", "y_m", "vx_mps", "vy_mps", "length_m", "width_m", "labels"):
            if np.shape(getattr(self, name)) != (n,):
                raise ValueError(f"PerceivedObstacles.{name} must have shape ({n},)")

    def with_rss(
        self, ego_key: tuple[float, ...], params: rss.RSSParams, state: rss.RSSState
    ) -> PerceivedObstacles:
        """These obstacles, carrying their RSS state with the ego (``rss.rss_state`` of the
        ego's ``ego_key`` = (x [m], road v_x [m/s], y [m], road v_y [m/s], length [m], width
        [m]) and of these obstacles with ``max(vx_mps, 0)``, under ``params``), which a caller
        that has computed it anyway hands to the planner so that it is not computed twice."""
        out = dataclasses.replace(self)
        object.__setattr__(out, "_rss", (ego_key, params, state))
        return out

    def rss_for(self, ego_key: tuple[float, ...], params: rss.RSSParams) -> rss.RSSState | None:
        """The state given to :meth:`with_rss` if it was for this ego key and these
        parameters (equal values), else None."""
        held = self._rss
        if held is None or held[0] != ego_key or (held[1] is not params and held[1] != params):
            return None
        return held[2]

    @staticmethod
    def empty() -> PerceivedObstacles:
        z = np.zeros(0)
        return PerceivedObstacles((), z, z, z, z, z, z, np.zeros(0, np.int8))

    def __len__(self) -> int:
        return len(self.ids)

    @property
    def emerged(self) -> np.ndarray:
        """Mask of obstacles labelled as emerged from the blind area."""
        return self.labels == Label.EMERGED


@dataclass(frozen=True)
class PlannerInput:
    """A frozen snapshot of what the ego perceives at ``time_s`` [s].

    ``road`` is the cross-section at the ego; ``corridor`` (None: ``road`` everywhere) the
    cross-sections along the road ahead, for the points of a local path. ``desired_speed_mps``
    is the speed the ego would drive on a free road (the road's limit times the vehicle's
    speed factor, capped by its top speed, or a configured cruise speed), None if unknown.
    """

    time_s: float
    ego: EgoState
    obstacles: PerceivedObstacles
    road: RoadGeometry
    corridor: RoadCorridor | None = None
    desired_speed_mps: float | None = None
    #: [m] how far ahead the ego's lane ends or stops leading along its route (None: never)
    lane_end_m: float | None = None


@dataclass(frozen=True)
class LocalPath:
    """Waypoints in the road frame over the horizon, arrays of shape (M,).

    ``t_s`` is the time of each waypoint from now [s], ``yaw_rad`` the path heading relative
    to the road; waypoint 0 is the ego's CoG.
    """

    t_s: FloatArray
    x_m: FloatArray
    y_m: FloatArray
    yaw_rad: FloatArray


@dataclass(frozen=True)
class PlannerDiagnostics:
    """What the planner computed at the ego's position (field units for forces).

    ``alpha1``/``alpha2`` are those of the most constraining emerged obstacle (largest alpha1,
    smallest alpha2); 1.0 when no obstacle is labelled emerged. ``rss`` holds the per-obstacle
    RSS state (gaps, safe distances, violation flags) in the order of the input obstacles.
    """

    fx: float
    fy: float
    alpha1: float
    alpha2: float
    local_minimum: bool
    force_attractive_x: float = 0.0
    force_edge_y: float = 0.0
    force_divider_y: float = 0.0
    force_obstacles_x: float = 0.0
    force_obstacles_y: float = 0.0
    accel_des_mps2: float = 0.0
    rss: rss.RSSState | None = None
    extra: dict[str, Any] = dataclasses.field(default_factory=dict)


@dataclass(frozen=True)
class PlannerOutput:
    """A local path, a speed reference [m/s] (never negative) and diagnostics."""

    path: LocalPath
    speed_ref_mps: float
    diagnostics: PlannerDiagnostics


class Planner(ABC):
    """Interface of every planner. Subclass it and implement :meth:`plan`.

    ``name`` is used in outputs. A planner may keep state between calls; :meth:`reset` is called
    before a run starts.
    """

    name: str = "planner"

    def reset(self) -> None:  # noqa: B027 - optional hook with a no-op default
        """Forget any state from a previous run."""

    @abstractmethod
    def plan(self, inp: PlannerInput) -> PlannerOutput:
        """Plan from a frozen perception snapshot."""


SpeedRefMode = Literal["constant", "field"]
#: [m/s] the speed below which the local path keeps the waypoint spacing of this speed
MIN_PATH_SPEED_MPS = 1.0


@dataclass(frozen=True)
class PFPlannerConfig:
    """Configuration of :class:`PFPlanner`.

    Attributes:
        name: planner name in outputs.
        speed_mode: "constant" (PF-CS: hold ``cruise_speed_mps``) or "field" (Eqs. 9-10).
        occlusion_aware: apply the Eqs. 7-8 weights to obstacles labelled emerged (PF-OAPP).
        cruise_speed_mps: speed held by PF-CS; None takes the ego's speed at the first call.
        horizon_s: length of the local path in time [s].
        path_dt_s: time between waypoints [s].
        field: potential-field gains.
        rss: RSS parameters of the obstacle ellipses and the violation check.
        speed: speed-reference parameters (Eqs. 9-10); its criterion force must equal the
            field's attractive force lambda*D_p (the force at constant speed, no obstacles).
        alpha2_rate_per_s: rate limit of alpha2 [1/s], the treatment of its jump at D_y = sigma_y.
        rss_proper_response: if True (not in the paper), the speed reference also obeys RSS's
            proper response: while a perceived obstacle ahead violates the safe distances
            both longitudinally and laterally, the ego brakes with at least ``rss.brake_min_mps2``.
        max_lateral_accel_mps2: if set, the local path starts at the ego's heading and turns
            towards the field's heading with a curvature of at most a / v^2 [m/s^2], so the
            path is one the car can drive; None (the paper's planners) follows the field's
            heading at once, however abruptly it changes.
        desired_speed_gain_per_s: our extension, None in the paper sets: the speed reference
            also tracks the input's desired speed, as a virtual cruise force
            ``M_v * k * (V_des - V)`` added to F_x in Eq. 9 (k in 1/s), with V_des as the
            speed limit of Eq. 10; PF-CS then cruises at V_des (reached at the same rate)
            instead of holding its first speed.
        rss_floor: our extension, off in the paper sets: a longitudinal safety floor. (1) The
            speed reference never exceeds the largest speed whose RSS longitudinal distance
            to each perceived obstacle ahead that is laterally RSS-unsafe fits in the gap
            (:func:`oapp_sumo.core.rss.max_safe_speed`); while one violates RSS, the ego
            brakes with at least ``rss.brake_min_mps2`` (RSS's proper response); the end of a
            lane the ego must leave counts as a standing leader. (2) Obstacles behind the ego
            do not push it forward in Eq. 9 (RSS makes the rear car responsible). (3) An
            obstacle behind the ego that overlaps it laterally (in its lane) exerts no force:
            it keeps its own distance, and the ego neither swerves nor speeds up for it.
            The same for PF-CS, PF-SP and PF-OAPP.
        rss_lateral_response: our extension, off in the paper sets: RSS's lateral proper
            response (Shalev-Shwartz et al. 2017, Sec. 3) towards a car that moves sideways
            into the ego. While a perceived obstacle beside the ego (lateral gap > 0) violates
            RSS (both gaps unsafe) and moves towards the ego faster than ``a_lat,max * rho``
            (:func:`oapp_sumo.core.blame.lateral_tolerance_mps`), the field's heading at the
            ego and at every waypoint is clipped to [0, max(0, psi)] for such a car on the
            right ([min(0, psi), 0] on the left; psi the ego's heading to the road): the path
            never heads towards it (the ego brakes its lateral motion towards it at the
            path's curvature limit) and turns no further away than the ego heads now, so the
            tracking controller gets no swerve-and-return S-bend whose second bend it would
            follow first. The same for PF-CS, PF-SP and PF-OAPP.
    """

    name: str = "pf-oapp"
    speed_mode: SpeedRefMode = "field"
    occlusion_aware: bool = True
    cruise_speed_mps: float | None = None
    horizon_s: float = 2.0
    path_dt_s: float = 0.1
    field: FieldParams = dataclasses.field(default_factory=FieldParams)
    rss: rss.RSSParams = dataclasses.field(default_factory=rss.RSSParams)
    speed: oapp.SpeedRefParams = dataclasses.field(
        default_factory=lambda: oapp.SpeedRefParams(virtual_mass=0.25, criterion_force=8.7)
    )
    alpha2_rate_per_s: float = 2.0
    max_lateral_accel_mps2: float | None = None
    rss_proper_response: bool = False
    desired_speed_gain_per_s: float | None = None
    rss_floor: bool = False
    rss_lateral_response: bool = False

    def __post_init__(self) -> None:
        if self.speed_mode not in ("constant", "field"):
            raise ValueError(
                f"PFPlannerConfig.speed_mode must be 'constant' or 'field', got {self.speed_mode!r}"
            )
        for name in ("horizon_s", "path_dt_s", "alpha2_rate_per_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"PFPlannerConfig.{name} must be > 0, got {v!r}")
        if self.path_dt_s > self.horizon_s:
            raise ValueError(
                f"PFPlannerConfig.path_dt_s must not exceed horizon_s, got {self.path_dt_s!r}"
            )
        fc = self.field.attractive_force
        if not math.isclose(self.speed.criterion_force, fc, rel_tol=1e-9, abs_tol=1e-12):
            raise ValueError(
                "PFPlannerConfig.speed.criterion_force must equal the attractive force "
                f"attraction_gain*preview_distance_m = {fc!r}, got {self.speed.criterion_force!r}"
            )
        c = self.cruise_speed_mps
        if c is not None and not (math.isfinite(c) and c >= 0):
            raise ValueError(f"PFPlannerConfig.cruise_speed_mps must be >= 0, got {c!r}")
        for name in ("max_lateral_accel_mps2", "desired_speed_gain_per_s"):
            a = getattr(self, name)
            if a is not None and not (math.isfinite(a) and a > 0):
                raise ValueError(f"PFPlannerConfig.{name} must be > 0, got {a!r}")


class PFPlanner(Planner):
    """Potential-field planner; PF-CS, PF-SP and PF-OAPP are configurations of it."""

    def __init__(self, config: PFPlannerConfig | None = None) -> None:
        self.config = config or PFPlannerConfig()
        self.name = self.config.name
        self._alpha2 = oapp.Alpha2Filter(max_rate_per_s=self.config.alpha2_rate_per_s)
        self._cruise_mps: float | None = self.config.cruise_speed_mps
        self._last_time_s: float | None = None
        self._speed_cache: tuple[float, oapp.SpeedRefParams] | None = None

    def _speed_params(self, speed_limit_mps: float) -> oapp.SpeedRefParams:
        """The speed parameters with another speed limit (the last one is kept: the
        desired speed seldom changes from one step to the next)."""
        last = self._speed_cache
        if last is None or last[0] != speed_limit_mps:
            last = (
                speed_limit_mps,
                dataclasses.replace(self.config.speed, speed_limit_mps=speed_limit_mps),
            )
            self._speed_cache = last
        return last[1]

    def reset(self) -> None:
        self._alpha2.reset()
        self._cruise_mps = self.config.cruise_speed_mps
        self._last_time_s = None

    # -- pieces ---------------------------------------------------------------------------
    def _obstacle_field(
        self, inp: PlannerInput, dt_s: float
    ) -> tuple[Obstacles, rss.RSSState | None, float, float]:
        """Ellipses and weights of the perceived obstacles at the current instant."""
        ego, ob, cfg = inp.ego, inp.obstacles, self.config
        if not len(ob):
            self._alpha2.update((), np.zeros(0), dt_s)
            return Obstacles.empty(), None, 1.0, 1.0
        ego_vx, ego_vy = ego.road_vx_mps, ego.road_vy_mps
        key = (ego.x_m, ego_vx, ego.y_m, ego_vy, ego.length_m, ego.width_m)
        state = ob.rss_for(key, cfg.rss)
        if state is None:
            state = rss.rss_state(
                ego.x_m,
                ego_vx,
                ego.y_m,
                ego_vy,
                ob.x_m,
                np.maximum(ob.vx_mps, 0.0),
                ob.y_m,
                ob.vy_mps,
                ego_length_m=ego.length_m,
                ego_width_m=ego.width_m,
                ob_length_m=ob.length_m,
                ob_width_m=ob.width_m,
                params=cfg.rss,
            )
        a_x, a_y = potential.ellipse_semi_axes(
            state.sigma_x_m,
            state.sigma_y_m,
            ego.length_m,
            ego.width_m,
            ob.length_m,
            ob.width_m,
            cfg.field,
        )
        w_x = np.ones(len(ob))
        w_y = np.ones(len(ob))
        alpha1 = alpha2 = 1.0
        idx = np.flatnonzero(ob.emerged) if cfg.occlusion_aware else np.zeros(0, int)
        if idx.size:
            a1, a2_raw = oapp.alpha_weights(
                state.gap_x_m[idx],
                state.gap_y_m[idx],
                state.sigma_x_m[idx],
                state.sigma_y_m[idx],
                cfg.field.sigma_min_m,
            )
            w_x[idx] = a1
            w_y[idx] = self._alpha2.update([ob.ids[i] for i in idx], a2_raw, dt_s)
            alpha1 = float(np.max(w_x[idx]))
            alpha2 = float(np.min(w_y[idx]))
        else:
            self._alpha2.update((), np.zeros(0), dt_s)
        if cfg.rss_floor:  # rule 3: a car behind in the ego's lane keeps its own distance
            beside = np.abs(ob.y_m - ego.y_m) < 0.5 * (ob.width_m + ego.width_m)
            behind = (ob.x_m < ego.x_m) & beside
            w_x[behind] = 0.0
            w_y[behind] = 0.0
        obstacles = Obstacles(ob.x_m, ob.y_m, np.asarray(a_x), np.asarray(a_y), w_x, w_y)
        return obstacles, state, alpha1, alpha2

    def _speed_ref(
        self, f: potential.NetForce, inp: PlannerInput, state: rss.RSSState | None
    ) -> tuple[float, float]:
        cfg = self.config
        ego = inp.ego
        v_des = cfg.cruise_speed_mps if cfg.cruise_speed_mps is not None else inp.desired_speed_mps
        tracking = cfg.desired_speed_gain_per_s is not None and v_des is not None
        if cfg.speed_mode == "constant" and not tracking:
            if self._cruise_mps is None:
                self._cruise_mps = ego.speed_mps
            v_ref, a_des = self._cruise_mps, 0.0
        else:
            fx = f.fx
            speed = cfg.speed
            if cfg.rss_floor and len(f.obstacle_x):  # rule 2: no push from behind
                behind = np.asarray(inp.obstacles.x_m) < ego.x_m
                fx -= float(np.sum(np.where(behind, np.maximum(f.obstacle_x, 0.0), 0.0)))
            if cfg.speed_mode == "constant":  # PF-CS: the field's F_x does not set its speed
                fx = speed.criterion_force
            if tracking:
                assert v_des is not None and cfg.desired_speed_gain_per_s is not None
                fx += speed.virtual_mass * cfg.desired_speed_gain_per_s * (v_des - ego.speed_mps)
                speed = self._speed_params(max(min(speed.speed_limit_mps, v_des), 1e-3))
            ref = oapp.speed_command(fx, ego.speed_mps, inp.road.curvature_1pm, speed)
            v_ref, a_des = float(ref.v_ref_mps), float(ref.a_des_mps2)
        if cfg.rss_floor and inp.lane_end_m is not None:  # the lane ends: a standing "leader"
            gap = max(inp.lane_end_m - 0.5 * ego.length_m, 0.0)
            v_ref = min(v_ref, float(rss.max_safe_speed(gap, 0.0, cfg.rss)))
        if state is None:
            return v_ref, a_des
        ahead = np.asarray(inp.obstacles.x_m) > ego.x_m
        violated = ahead & np.asarray(state.violation, dtype=bool)
        if (cfg.rss_proper_response or cfg.rss_floor) and np.any(violated):
            a_des = min(a_des, -cfg.rss.brake_min_mps2)
            v_ref = min(v_ref, max(0.0, ego.speed_mps + a_des * cfg.speed.sample_time_s))
        if cfg.rss_floor:  # rule 1: never faster than the RSS distance to a leader allows
            leaders = ahead & np.asarray(state.lat_unsafe, dtype=bool)
            if np.any(leaders):
                v_safe = rss.max_safe_speed(
                    np.maximum(np.asarray(state.gap_x_m)[leaders], 0.0),
                    np.maximum(np.asarray(inp.obstacles.vx_mps)[leaders], 0.0),
                    cfg.rss,
                )
                v_ref = min(v_ref, float(np.min(v_safe)))
        return v_ref, a_des

    def _heading_bounds(self, inp: PlannerInput, state: rss.RSSState | None) -> tuple[float, float]:
        """(lo, hi) [rad]: the path headings (relative to the road) the RSS lateral proper
        response allows (``rss_lateral_response``); (-inf, inf) when it does not apply.

        An obstacle presses from its side while it is beside the ego (lateral gap > 0), in
        RSS violation with it and moving towards it faster than ``a_lat,max * rho`` [m/s].
        Pressed from the right: (0, max(0, psi)); from the left: (min(0, psi), 0); from
        both: (0, 0); psi = the ego's heading [rad].
        """
        cfg = self.config
        if not cfg.rss_lateral_response or state is None:
            return -math.inf, math.inf
        ego, ob = inp.ego, inp.obstacles
        dy = np.asarray(ob.y_m) - ego.y_m
        beside = np.abs(dy) > 0.5 * (np.asarray(ob.width_m) + ego.width_m)
        side = np.sign(dy)  # +1: the obstacle is on the ego's left
        towards_ego_mps = -side * np.asarray(ob.vy_mps)
        pressing = (
            beside
            & np.asarray(state.violation, dtype=bool)
            & (towards_ego_mps > lateral_tolerance_mps(cfg.rss))
        )
        right, left = bool(np.any(pressing & (side < 0))), bool(np.any(pressing & (side > 0)))
        yaw = ego.yaw_rad
        lo = 0.0 if right else (min(0.0, yaw) if left else -math.inf)
        hi = 0.0 if left else (max(0.0, yaw) if right else math.inf)
        return lo, hi

    def _path(
        self,
        inp: PlannerInput,
        obstacles: Obstacles,
        speed_mps: float,
        first_heading: float,
        heading_bounds: tuple[float, float] = (-math.inf, math.inf),
    ) -> LocalPath:
        """Follow the field from the ego with obstacles predicted at constant velocity, the
        field's heading clipped to ``heading_bounds`` [rad] (:meth:`_heading_bounds`)."""
        cfg = self.config
        lo, hi = heading_bounds
        first_heading = min(max(first_heading, lo), hi)
        n = round(cfg.horizon_s / cfg.path_dt_s) + 1
        t = np.arange(n) * cfg.path_dt_s
        ob = inp.obstacles
        # A standing ego still gets a path with distinct waypoints (its geometry at 1 m/s).
        step_m = max(speed_mps, MIN_PATH_SPEED_MPS) * cfg.path_dt_s
        a_lat = cfg.max_lateral_accel_mps2
        if a_lat is None:
            x, y, heading = inp.ego.x_m, inp.ego.y_m, first_heading
            turn_max = math.inf
        else:  # curvature a / v^2 (v floored at 5 m/s): a path the car can follow
            x, y, heading = inp.ego.x_m, inp.ego.y_m, inp.ego.yaw_rad
            turn_max = a_lat / max(speed_mps, 5.0) ** 2 * step_m
            heading += max(-turn_max, min(turn_max, first_heading - heading))
        field = potential.PathField(obstacles, ob.vx_mps, ob.vy_mps, t, inp.ego.width_m, cfg.field)
        xs, ys, yaws = field.follow(x, y, heading, step_m, turn_max, lo, hi, inp.road, inp.corridor)
        return LocalPath(t, xs, ys, yaws)

    # -- interface ------------------------------------------------------------------------
    def plan(self, inp: PlannerInput) -> PlannerOutput:
        """Field at the ego (Eqs. 5-8), speed reference (Eqs. 9-10) and the local path."""
        dt_s = 0.0 if self._last_time_s is None else max(inp.time_s - self._last_time_s, 0.0)
        self._last_time_s = inp.time_s
        obstacles, state, alpha1, alpha2 = self._obstacle_field(inp, dt_s)
        cfg = self.config
        f = potential.net_force(
            inp.ego.x_m, inp.ego.y_m, inp.road, inp.ego.width_m, obstacles, cfg.field
        )
        speed_ref, accel_des = self._speed_ref(f, inp, state)
        bounds = self._heading_bounds(inp, state)
        path = self._path(inp, obstacles, speed_ref, f.heading_rad, bounds)
        diag = PlannerDiagnostics(
            fx=f.fx,
            fy=f.fy,
            alpha1=alpha1,
            alpha2=alpha2,
            local_minimum=f.state is FieldState.LOCAL_MINIMUM,
            force_attractive_x=f.attractive_x,
            force_edge_y=f.edge_y,
            force_divider_y=f.divider_y,
            force_obstacles_x=float(np.sum(f.obstacle_x)),
            force_obstacles_y=float(np.sum(f.obstacle_y)),
            accel_des_mps2=accel_des,
            rss=state,
        )
        return PlannerOutput(path, speed_ref, diag)


def pf_cs(**overrides: Any) -> PFPlanner:
    """PF-CS: potential-field path, constant speed."""
    return PFPlanner(
        PFPlannerConfig(name="pf-cs", speed_mode="constant", occlusion_aware=False, **overrides)
    )


def pf_sp(**overrides: Any) -> PFPlanner:
    """PF-SP: potential-field path and speed reference, no occlusion awareness."""
    return PFPlanner(
        PFPlannerConfig(name="pf-sp", speed_mode="field", occlusion_aware=False, **overrides)
    )


def pf_oapp(**overrides: Any) -> PFPlanner:
    """PF-OAPP: PF-SP plus the Eqs. 7-8 reweighting of obstacles emerged from the blind area."""
    return PFPlanner(
        PFPlannerConfig(name="pf-oapp", speed_mode="field", occlusion_aware=True, **overrides)
    )
