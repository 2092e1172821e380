"""One controlled step of the ego, with no SUMO in it: perceive → plan → control → dynamics.

:func:`ego_step` takes what SUMO showed at time ``t`` (the vehicles around the ego, in our
world frame) and the ego's state, and returns the ego's state at ``t + dt`` and a
:class:`StepRecord` of everything computed, which recording, metrics and actors read. The
loop (:mod:`oapp_sumo.sim.runner`) puts the new state back into SUMO.

Frames: world = SUMO's x/y [m], headings [rad] counter-clockwise from +x, the ego's
reference point its centre of gravity (CoG); road = Frenet along the road frame's reference
line (``s`` along, ``d`` positive to the left). Other vehicles are box centres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from oapp_sumo.core import dynamics, frames, rss
from oapp_sumo.core.control import TrackingController
from oapp_sumo.core.perception import Perception, PerceptionFrame
from oapp_sumo.core.potential import RoadGeometry
from oapp_sumo.planning.planner import (
    EgoState,
    PerceivedObstacles,
    Planner,
    PlannerInput,
    PlannerOutput,
)
from oapp_sumo.sim.planner_guard import guarded_plan
from oapp_sumo.sim.road_model import RouteRoad, route_view, speed_ahead_mps
from oapp_sumo.sim.sumo_adapter import VehicleBatch
from oapp_sumo.sim.timing import StepTimer


@dataclass(frozen=True)
class EgoSetup:
    """What stays fixed over a run: the ego's vehicle, sensor mount and RSS parameters.

    ``sensor_mount_m`` is the sensor's (x, y) in the ego's body frame from the CoG [m];
    ``rss`` are the ground-truth RSS parameters of the run (for the violation metric and for
    clearing perception labels), whatever the planner.
    """

    vehicle: dynamics.BicycleParams
    sensor_mount_m: tuple[float, float]
    rss: rss.RSSParams
    #: the ego driver's speed factor (desired speed over the road's limit) and top speed [m/s]
    speed_factor: float = 1.0
    max_speed_mps: float = math.inf
    #: [s] the planner's horizon: the road ahead is handed over for this long at the ego's speed
    horizon_s: float = 2.0
    #: [m/s^2] the lateral acceleration the desired speed allows in curves ahead, and the
    #: deceleration it plans with to be slow enough there
    curve_lat_accel_mps2: float = 4.0
    preview_decel_mps2: float = 2.0


@dataclass(frozen=True)
class StepRecord:
    """Everything computed at one step (world frame unless named), for callbacks and actors."""

    time_s: float
    ego: dynamics.BicycleState
    ego_box: np.ndarray
    steer_rad: float
    accel_mps2: float
    around: VehicleBatch
    perception: PerceptionFrame
    plan: PlannerOutput
    path_xy: np.ndarray
    s_m: float
    d_m: float
    yaw_rel_rad: float
    lane_index: int
    rss_violation: bool
    sensor_xy: np.ndarray
    #: how many vehicles the planner was given (perceived: visible or emerged)
    perceived_count: int
    #: the controller's distance of the CoG from the local path [m], left positive
    cross_track_m: float
    #: road-frame s, d [m] of the centres of ``around`` (computed once, for every consumer)
    around_s_m: np.ndarray
    around_d_m: np.ndarray
    #: the road's cross-section at the ego and its lane there (None: on no drivable lane)
    road: RoadGeometry
    ego_slot: int | None
    #: (N, 2) road-frame velocity [m/s] of ``around`` relative to the ego's (along, across)
    around_rel_v_mps: np.ndarray
    #: the ground-truth RSS state of each vehicle of ``around`` w.r.t. the ego
    around_rss: rss.RSSState
    #: (N,) bool: each vehicle of ``around`` closes on the ego (:func:`closing_mask`)
    around_closing: np.ndarray
    #: the planner's plan was not finite: the ego braked in lane instead
    #: (:func:`oapp_sumo.sim.planner_guard.brake_in_lane`)
    planner_fallback: bool = False


def ego_box(state: dynamics.BicycleState, veh: dynamics.BicycleParams) -> np.ndarray:
    """The ego's box ``[x_center_m, y_center_m, length_m, width_m, heading_rad]``."""
    off = veh.dist_cog_to_front_bumper_m - 0.5 * veh.length_m
    c, s = math.cos(state.yaw_rad), math.sin(state.yaw_rad)
    return np.array(
        [state.x_m + off * c, state.y_m + off * s, veh.length_m, veh.width_m, state.yaw_rad]
    )


def _ground_truth_rss(
    ego_rf: EgoState,
    s_o: np.ndarray,
    d_o: np.ndarray,
    vs: np.ndarray,
    vd: np.ndarray,
    around: VehicleBatch,
    setup: EgoSetup,
) -> rss.RSSState:
    """The RSS state of each vehicle around the ego (ground truth), as (N,) arrays."""
    if not len(around):
        empty, none = np.zeros(0), np.zeros(0, bool)
        return rss.RSSState(empty, empty, empty, empty, none, none, none)
    gt = rss.rss_state(
        ego_rf.x_m,
        ego_rf.road_vx_mps,
        ego_rf.y_m,
        ego_rf.road_vy_mps,
        s_o,
        np.maximum(vs, 0.0),
        d_o,
        vd,
        ego_length_m=setup.vehicle.length_m,
        ego_width_m=setup.vehicle.width_m,
        ob_length_m=around.length_m,
        ob_width_m=around.width_m,
        params=setup.rss,
    )
    return rss.RSSState(*(np.atleast_1d(np.asarray(a)) for a in gt))


#: [m/s] a vehicle closes on the ego laterally when it moves towards it faster than this, and
#: longitudinally when the bumper gap shrinks faster than this
CLOSING_LAT_MPS = 0.1
CLOSING_LON_MPS = 0.1


def closing_speeds(
    ds_m: np.ndarray, dd_m: np.ndarray, rel_vs_mps: np.ndarray, rel_vd_mps: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(N,) longitudinal and lateral closing speeds [m/s] (positive: coming closer).

    ``ds_m``, ``dd_m`` are the road-frame offsets of the vehicles from the ego (theirs minus
    the ego's), ``rel_*`` their road-frame velocities relative to the ego's. At a zero offset
    the speed counts as not closing (0).
    """
    lon = -np.sign(ds_m) * rel_vs_mps
    lat = -np.sign(dd_m) * rel_vd_mps
    return lon + 0.0, lat + 0.0


def closing_mask(
    ds_m: np.ndarray,
    dd_m: np.ndarray,
    rel_vs_mps: np.ndarray,
    rel_vd_mps: np.ndarray,
    gap_x_m: np.ndarray,
) -> np.ndarray:
    """(N,) bool: the vehicle moves towards the ego laterally faster than
    :data:`CLOSING_LAT_MPS`, or its bumper gap ``gap_x_m`` (open) shrinks faster than
    :data:`CLOSING_LON_MPS`. Perception keeps such a car ``EMERGED`` (its rule 5)."""
    lon, lat = closing_speeds(ds_m, dd_m, rel_vs_mps, rel_vd_mps)
    return (lat > CLOSING_LAT_MPS) | ((gap_x_m > 0.0) & (lon > CLOSING_LON_MPS))


#: [-] the share of the desired speed given up when the route's pull is full
ROUTE_SLOWDOWN = 0.3
#: [s] the longest period of the tracking controller (it runs several times in a longer step)
CONTROL_PERIOD_S = 0.05
#: [m] how far beyond the drivable edges a vehicle's side may be and still count as on our road
CARRIAGEWAY_MARGIN_M = 0.5


def _on_carriageway(
    road_model: RouteRoad, s_m: np.ndarray, d_m: np.ndarray, width_m: np.ndarray
) -> np.ndarray:
    """(N,) bool: each vehicle's box reaches the drivable part of the ego's road at its s."""
    if not len(s_m):
        return np.zeros(0, bool)
    d_lower, d_upper = road_model.d_bounds_m(s_m)
    half = 0.5 * width_m + CARRIAGEWAY_MARGIN_M
    inside = (d_m + half >= d_lower) & (d_m - half <= d_upper)
    within = (s_m >= 0.0) & (s_m <= road_model.length_m)
    return inside | ~within  # beyond the route's ends the road is unknown: keep them


def ego_step(
    t: float,
    dt: float,
    state: dynamics.BicycleState,
    around: VehicleBatch,
    road_model: RouteRoad,
    setup: EgoSetup,
    perception: Perception,
    planner: Planner,
    controller: TrackingController,
    *,
    timer: StepTimer | None = None,
) -> tuple[dynamics.BicycleState, StepRecord]:
    """Perceive, plan, track and integrate the ego from ``t`` to ``t + dt`` [s].

    ``timer`` (benchmarks) gets a lap after each phase: state, perception, planner, control.
    """
    line, veh = road_model.reference, setup.vehicle
    # Observe: the ego and the others in the road frame.
    s_e, d_e, h_e = line.to_frenet(state.x_m, state.y_m)
    yaw_rel = frames.wrap_angle_rad(state.yaw_rad - h_e)
    ego_rf = EgoState(
        x_m=s_e,
        y_m=d_e,
        yaw_rad=yaw_rel,
        speed_mps=state.vx_mps,
        vy_mps=state.vy_mps,
        yaw_rate_rps=state.yaw_rate_rps,
        length_m=veh.length_m,
        width_m=veh.width_m,
    )
    s_o, d_o, h_o = (np.asarray(a, float) for a in line.to_frenet(around.x_m, around.y_m))
    vx_w, vy_w = around.velocity_xy()
    c, s = np.cos(h_o), np.sin(h_o)
    vs = vx_w * c + vy_w * s
    vd = -vx_w * s + vy_w * c
    gt = _ground_truth_rss(ego_rf, s_o, d_o, vs, vd, around, setup)
    violation = gt.violation
    rel_v = np.stack([vs - ego_rf.road_vx_mps, vd - ego_rf.road_vy_mps], -1).reshape(-1, 2)
    closing = closing_mask(s_o - s_e, d_o - d_e, rel_v[:, 0], rel_v[:, 1], gt.gap_x_m)
    if timer is not None:
        timer.lap("state")
    # Perceive.
    cy, sy = math.cos(state.yaw_rad), math.sin(state.yaw_rad)
    mx, my = setup.sensor_mount_m
    sensor_xy = np.array([state.x_m + mx * cy - my * sy, state.y_m + mx * sy + my * cy])
    frame = perception.update(
        t, sensor_xy, state.yaw_rad, around.ids, around.boxes(), ~violation, closing
    )
    if timer is not None:
        timer.lap("perception")
    # The planner gets what the sensor sees on our carriageway: a car on another road (a
    # parallel ramp, the other direction) blocks the view but is no obstacle of ours.
    on_road = _on_carriageway(road_model, s_o, d_o, around.width_m)
    idx = np.flatnonzero(frame.perceived_mask & on_road)
    obstacles = PerceivedObstacles(
        ids=tuple(around.ids[i] for i in idx),
        x_m=s_o[idx],
        y_m=d_o[idx],
        vx_mps=vs[idx],
        vy_mps=vd[idx],
        length_m=around.length_m[idx],
        width_m=around.width_m[idx],
        labels=frame.labels[idx],
    ).with_rss(  # the ground truth of the perceived: the planner's RSS if its parameters match
        (
            ego_rf.x_m,
            ego_rf.road_vx_mps,
            ego_rf.y_m,
            ego_rf.road_vy_mps,
            setup.vehicle.length_m,
            setup.vehicle.width_m,
        ),
        setup.rss,
        rss.RSSState(*(a[idx] for a in gt)),
    )
    # Plan, on the road ahead as the route sees it.
    ahead_m = max(state.vx_mps, 0.0) * setup.horizon_s + 10.0
    view = route_view(road_model, s_e, d_e, state.vx_mps, ahead_m)
    road = view.here
    preview_m = max(state.vx_mps, setup.max_speed_mps if math.isfinite(setup.max_speed_mps) else 0)
    desired = min(
        setup.max_speed_mps,
        speed_ahead_mps(
            road_model,
            s_e,
            setup.speed_factor,
            setup.curve_lat_accel_mps2,
            setup.preview_decel_mps2,
            preview_m**2 / (2.0 * setup.preview_decel_mps2) + 20.0,
        ),
    )
    # A lane change the route needs soon: want to go slower, so that a car beside in the
    # target lane passes and leaves a gap (as a driver looking for one does).
    desired *= 1.0 - ROUTE_SLOWDOWN * road.route_pull
    plan, fallback = guarded_plan(  # a planner's failure is reported as the planner's
        planner,
        PlannerInput(
            t,
            ego_rf,
            obstacles,
            road,
            corridor=view.corridor,
            desired_speed_mps=desired,
            lane_end_m=view.lane_end_m,
        ),
        dt,
    )
    if timer is not None:
        timer.lap("planner")
    # Control and propagate.
    p = plan.path
    px, py, ph = line.to_world(p.x_m, p.y_m)
    path_xy = np.stack([px, py], -1)
    path_yaw = np.asarray(ph) + p.yaw_rad
    v_ref = max(plan.speed_ref_mps, 0.0)
    # The controller runs at least every CONTROL_PERIOD_S on the step's path: a user's SUMO
    # step may be 0.2-1 s, far slower than a steering loop may be.
    n_ctrl = max(1, math.ceil(dt / CONTROL_PERIOD_S - 1e-9))
    h = dt / n_ctrl
    u = controller.command(state, path_xy, path_yaw, v_ref, h)
    new_state = dynamics.step(state, u, h, veh)
    for _ in range(n_ctrl - 1):
        new_state = dynamics.step(
            new_state, controller.command(new_state, path_xy, path_yaw, v_ref, h), h, veh
        )
    if timer is not None:
        timer.lap("control")
    record = StepRecord(
        time_s=t,
        ego=state,
        ego_box=ego_box(state, veh),
        steer_rad=u.steer_rad,
        accel_mps2=u.accel_mps2,
        around=around,
        perception=frame,
        plan=plan,
        path_xy=path_xy,
        s_m=s_e,
        d_m=d_e,
        yaw_rel_rad=yaw_rel,
        lane_index=road.lane_index(d_e),
        rss_violation=bool(violation.any()),
        sensor_xy=sensor_xy,
        perceived_count=len(idx),
        cross_track_m=controller.diagnostics.cross_track_error_m,
        around_s_m=s_o,
        around_d_m=d_o,
        road=road,
        ego_slot=view.ego_slot,
        around_rel_v_mps=rel_v,
        around_rss=gt,
        around_closing=closing,
        planner_fallback=fallback,
    )
    return new_state, record
