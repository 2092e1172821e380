"""The co-simulation loop: SUMO traffic, perception, planner, tracking controller, dynamics.

Per SUMO step (state time ``t``): read the vehicles around the ego (one context
subscription), label them (occlusion, emergence), check RSS on the ground truth, plan on what
the ego perceives, track the local path with the controller, integrate the dynamic bicycle
over the step and place the ego back into SUMO with ``moveToXY``. Recording, FCD and metrics
hang off the loop as callbacks (:class:`RunCallback`, no-op defaults).

Frames: the world frame is SUMO's x/y with headings in radians counter-clockwise from +x;
the road frame (for the planner) is Frenet along lane 0's centre line of the ego's route
(``s`` along, ``d`` positive to the left, lane 0's centre at ``d = 0``).
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
import yaml

from oapp_sumo.config.loader import UserError, to_plain
from oapp_sumo.config.parameter_sets import PlannerSet
from oapp_sumo.config.run_folder import TRACE_COLUMNS
from oapp_sumo.config.scenario import Event, Scenario
from oapp_sumo.core import dynamics, frames, rss
from oapp_sumo.core.control import TrackingController
from oapp_sumo.core.geometry import boxes_overlap
from oapp_sumo.core.occlusion import SensorParams
from oapp_sumo.core.perception import Perception, PerceptionFrame
from oapp_sumo.core.potential import RoadGeometry
from oapp_sumo.planning.planner import (
    EgoState,
    PerceivedObstacles,
    Planner,
    PlannerInput,
    PlannerOutput,
)
from oapp_sumo.sim.sumo_adapter import SumoAdapter, VehicleBatch

COLLISION_ACTIONS = ("none", "warn", "teleport", "remove")
#: [m] how far the ego's centre may be beyond an outer edge line before the run ends
#: with ``end_reason = "left_road"`` (half a car width: the car is then mostly off the road).
OFF_ROAD_MARGIN_M = 0.9


@dataclass(frozen=True)
class StepRecord:
    """Everything computed at one step, handed to callbacks (world frame unless named)."""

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
    row: tuple[float, ...]
    #: road-frame s, d [m] of the centres of ``around`` (computed once, for every callback)
    around_s_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    around_d_m: np.ndarray = field(default_factory=lambda: np.zeros(0))


class RunCallback:
    """Hooks of the loop; subclass and override what you need (defaults do nothing)."""

    def on_wait(self, run: Run, time_s: float) -> None:
        """Called after every step before the ego departs (``run.sumo`` is running)."""

    def on_start(self, run: Run) -> None:
        """Called once the ego is under control."""

    def on_step(self, record: StepRecord) -> None:
        """Called after every controlled step."""

    def on_end(self, summary: dict[str, Any]) -> None:
        """Called with the summary, also after an error."""

    def result(self) -> Any:
        """What the callback hands back from an isolated run (picklable; default None)."""
        return None


class TraceWriter(RunCallback):
    """Writes ``trace.csv`` in buffered chunks, so a crash loses at most one chunk."""

    def __init__(self, path: Path, flush_every: int = 200) -> None:
        self._file: IO[str] = path.open("w", newline="", encoding="utf-8")
        self._csv = csv.writer(self._file)
        self._csv.writerow(TRACE_COLUMNS)
        self._rows: list[tuple[float, ...]] = []
        self._flush_every = flush_every

    def on_step(self, record: StepRecord) -> None:
        self._rows.append(record.row)
        if len(self._rows) >= self._flush_every:
            self.flush()

    def flush(self) -> None:
        self._csv.writerows(_fmt(r) for r in self._rows)
        self._rows.clear()
        self._file.flush()

    def on_end(self, summary: dict[str, Any]) -> None:
        self.flush()
        self._file.close()


def _fmt(row: Sequence[float]) -> list[str]:
    return [repr(round(v, 9)) if isinstance(v, float) else str(v) for v in row]


@dataclass
class Metrics(RunCallback):
    """Running metrics of the ego for ``summary.json``."""

    step_s: float
    steer_limit_rad: float
    start_lane_center_d_m: float = 0.0
    steps: int = 0
    max_lat_dev_m: float = 0.0
    max_abs_yaw_deg: float = 0.0
    max_abs_sideslip_deg: float = 0.0
    max_abs_steer_deg: float = 0.0
    steer_saturated_s: float = 0.0
    min_speed_mps: float = math.inf
    rss_violation_s: float = 0.0
    local_minimum: bool = False
    local_minimum_first_s: float | None = None
    min_gap_m: float = math.inf

    def on_step(self, r: StepRecord) -> None:
        self.steps += 1
        self.max_lat_dev_m = max(self.max_lat_dev_m, abs(r.d_m - self.start_lane_center_d_m))
        self.max_abs_yaw_deg = max(self.max_abs_yaw_deg, abs(math.degrees(r.yaw_rel_rad)))
        self.max_abs_sideslip_deg = max(
            self.max_abs_sideslip_deg, abs(math.degrees(r.ego.sideslip_rad))
        )
        self.max_abs_steer_deg = max(self.max_abs_steer_deg, abs(math.degrees(r.steer_rad)))
        if abs(r.steer_rad) >= self.steer_limit_rad - 1e-9:
            self.steer_saturated_s += self.step_s
        self.min_speed_mps = min(self.min_speed_mps, r.ego.vx_mps)
        if r.rss_violation:
            self.rss_violation_s += self.step_s
        if r.plan.diagnostics.local_minimum and not self.local_minimum:
            self.local_minimum = True
            self.local_minimum_first_s = r.time_s


@dataclass
class Run:
    """State of one run while it goes (what callbacks may look at)."""

    scenario: Scenario
    planners: PlannerSet
    seed: int
    end_s: float
    out_dir: Path
    sumo_args: list[str]
    sumo: SumoAdapter | None = None
    centerline: frames.Centerline | None = None
    road: RoadGeometry | None = None


def sumo_arguments(
    scenario: Scenario, seed: int, out_dir: Path, fcd_path: Path | None
) -> list[str]:
    """SUMO's command line (without the binary) for a study-grade run."""
    if scenario.sumocfg:
        args = ["-c", scenario.sumocfg]
    else:
        args = ["-n", str(scenario.network)]
        if scenario.routes:
            args += ["-r", ",".join(scenario.routes)]
        if scenario.additional:
            args += ["-a", ",".join(scenario.additional)]
    ego = scenario.ego.id
    args += [
        "--step-length",
        repr(scenario.step_length_s),
        "--seed",
        str(seed),
        "--lateral-resolution",
        repr(scenario.lateral_resolution_m),
        "--collision.action",
        "warn",
        "--collision.mingap-factor",
        "0",
        "--collision.check-junctions",
        "true",
        "--time-to-teleport",
        "-1",
        "--device.ssm.explicit",
        ego,
        "--device.ssm.measures",
        "TTC DRAC PET",
        "--device.ssm.file",
        str(out_dir / "ssm.xml"),
        "--no-step-log",
        "true",
        "--no-warnings",
        "true",
        "--duration-log.disable",
        "true",
        "--threads",
        "1",
    ]
    if fcd_path is not None:
        args += ["--fcd-output", str(fcd_path), "--precision", "4"]
    extra = list(scenario.sumo_options)
    # An option the user gives replaces ours (SUMO refuses an option set twice).
    given = {o for o in extra if o.startswith("-")}
    kept: list[str] = []
    i = 0
    while i < len(args):
        if args[i] in given and args[i] not in ("-n", "-r", "-a", "-c"):
            i += 2
            continue
        kept.append(args[i])
        i += 1
    args = kept
    if "--collision.action" in extra:
        i = extra.index("--collision.action")
        value = extra[i + 1] if i + 1 < len(extra) else ""
        if value not in COLLISION_ACTIONS:
            raise UserError(
                f"scenario '{scenario.name}': key 'sumo_options': --collision.action {value!r} "
                f"is not allowed; expected one of {', '.join(COLLISION_ACTIONS)}"
            )
    return args + extra


FCD_SUFFIXES = (".xml", ".xml.gz", ".csv", ".parquet")


def check_fcd_path(path: Path) -> None:
    if not str(path).endswith(FCD_SUFFIXES):
        raise UserError(
            f"--fcd: value '{path}' is not allowed; expected a file ending in "
            + ", ".join(FCD_SUFFIXES)
        )


class _EventScheduler:
    """Fires the scenario's scripted events once each."""

    def __init__(self, events: Sequence[Event]) -> None:
        self._pending = list(events)
        self.fired: list[dict[str, Any]] = []

    def poll(
        self, sumo: SumoAdapter, t: float, ego_s: float | None, s_of: dict[str, float]
    ) -> None:
        for ev in list(self._pending):
            w = ev.when
            due = (w.at_s is not None and t >= w.at_s - 1e-9) or (
                w.ahead_of_ego_below_m is not None
                and ego_s is not None
                and ev.vehicle in s_of
                and 0.0 <= s_of[ev.vehicle] - ego_s < w.ahead_of_ego_below_m
            )
            if not due:
                continue
            self._pending.remove(ev)
            if not sumo.has_vehicle(ev.vehicle):
                self.fired.append({"time_s": t, "vehicle": ev.vehicle, "skipped": "not present"})
                continue
            if ev.action == "lane_change":
                try:
                    sumo.start_lane_change(
                        ev.vehicle, int(ev.to_lane or 0), ev.lateral_speed_mps, ev.lateral_offset_m
                    )
                except ValueError as exc:  # a lane the road does not have: the user's input
                    raise UserError(f"key 'events': {exc}") from None
            else:
                sumo.set_desired_speed(ev.vehicle, float(ev.speed_mps or 0.0))
            self.fired.append({"time_s": t, "vehicle": ev.vehicle, "action": ev.action})


def _road_state(
    line: frames.Centerline, x: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    s, d, h = line.to_frenet(x, y)
    return np.asarray(s, float), np.asarray(d, float), np.asarray(h, float)


def _ego_box(state: dynamics.BicycleState, veh: dynamics.BicycleParams) -> np.ndarray:
    off = veh.dist_cog_to_front_bumper_m - 0.5 * veh.length_m
    c, s = math.cos(state.yaw_rad), math.sin(state.yaw_rad)
    return np.array(
        [state.x_m + off * c, state.y_m + off * s, veh.length_m, veh.width_m, state.yaw_rad]
    )


class Simulation:
    """One co-simulation run: build with a scenario and a planner set, then :meth:`run`."""

    def __init__(
        self,
        scenario: Scenario,
        planners: PlannerSet,
        out_dir: Path,
        *,
        seed: int | None = None,
        end_s: float | None = None,
        fcd_path: Path | None = None,
        callbacks: Sequence[RunCallback] = (),
        progress: bool = True,
    ) -> None:
        if fcd_path is not None:
            check_fcd_path(fcd_path)
        self.scenario = scenario
        self.planners = planners
        self.seed = scenario.seed if seed is None else seed
        if self.seed < 0:
            raise UserError(f"--seed: value {self.seed} is not allowed; expected an integer >= 0")
        self.end_s = scenario.duration_s if end_s is None else end_s
        if not (math.isfinite(self.end_s) and self.end_s >= scenario.step_length_s):
            raise UserError(
                f"--end: value {self.end_s} is not allowed; expected seconds >= the step length "
                f"({scenario.step_length_s} s)"
            )
        self.out_dir = Path(out_dir)
        self.fcd_path = fcd_path
        self.extra_callbacks = list(callbacks)
        self.progress = progress

    # ------------------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Run to the end; writes summary.json, trace.csv and config.yaml into out_dir."""
        sc, ps = self.scenario, self.planners
        out = self.out_dir
        out.mkdir(parents=True, exist_ok=True)
        args = sumo_arguments(sc, self.seed, out, self.fcd_path)
        run = Run(sc, ps, self.seed, self.end_s, out, args)
        (out / "config.yaml").write_text(
            yaml.safe_dump(
                {
                    "scenario": to_plain(sc),
                    "seed": self.seed,
                    "end_s": self.end_s,
                    "planner": ps.resolved(),
                    "sumo_args": args,
                    "fcd": str(self.fcd_path) if self.fcd_path else None,
                },
                sort_keys=False,
            ),
            encoding="utf-8",
        )
        dt = sc.step_length_s
        metrics = Metrics(step_s=dt, steer_limit_rad=ps.controller.steer_max_rad)
        trace = TraceWriter(out / "trace.csv")
        callbacks: list[RunCallback] = [trace, metrics, *self.extra_callbacks]
        summary: dict[str, Any] = {
            "planner": ps.name,
            "scenario": sc.name,
            "seed": self.seed,
        }
        wall0 = time.perf_counter()
        end_reason = "end_time"
        perception = Perception(
            SensorParams(range_m=sc.sensor.range_m, fov_rad=math.radians(sc.sensor.fov_deg)),
            ps.perception,
        )
        planner: Planner = ps.make_planner()
        planner.reset()
        controller = TrackingController(ps.controller, ps.vehicle)
        events = _EventScheduler(sc.events)
        veh = ps.vehicle
        ego_id = sc.ego.id
        state: dynamics.BicycleState | None = None
        ego_pairs: set[str] = set()  # vehicles overlapping the ego at the previous step
        collision_events: list[dict[str, Any]] = []
        sumo = SumoAdapter()
        run.sumo = sumo
        bar = None
        sim_time = 0.0
        try:
            try:
                sumo.start(args)
            except Exception as exc:  # SUMO refused its inputs: a user error
                raise UserError(
                    f"SUMO did not start: {str(exc).strip().splitlines()[-1]}"
                ) from None
            summary["sumo_version"] = sumo.version
            n_steps = round(self.end_s / dt)
            if self.progress:
                from tqdm import tqdm

                bar = tqdm(
                    total=n_steps, unit="step", delay=2.0, leave=False, desc=f"{sc.name} {ps.name}"
                )
            seen_ego = False
            for _ in range(n_steps):
                t = sumo.step() - dt  # the state after the step belongs to t (as in FCD)
                sim_time = t + dt
                if bar is not None:
                    bar.update(1)
                sumo_coll = [c for c in sumo.collisions() if ego_id in (c.collider, c.victim)]
                if state is None:
                    if not sumo.has_vehicle(ego_id):
                        for cb in callbacks:
                            cb.on_wait(run, t)
                        if seen_ego or sumo.min_expected() == 0:
                            end_reason = "ego_never_departed" if not seen_ego else "ego_left"
                            break
                        events.poll(sumo, t, None, {})
                        continue
                    seen_ego = True
                    state = self._take_control(sumo, run, controller)
                    for cb in callbacks:
                        cb.on_start(run)
                    _s0, d0, _ = _road_state(
                        run.centerline, np.array([state.x_m]), np.array([state.y_m])
                    )
                    lane0 = run.road.lane_index(float(d0[0]))
                    metrics.start_lane_center_d_m = float(run.road.lane_centers_y_m[lane0])
                elif not sumo.has_vehicle(ego_id):
                    end_reason = "ego_left"
                    break
                around = sumo.read_around(ego_id)
                state, record = self._control_step(
                    sumo, t, dt, state, around, perception, planner, controller, run, veh
                )
                # Our oriented-box check plus SUMO's lane-based one; one event per onset.
                overlap = boxes_overlap(record.ego_box, around.boxes()) if len(around) else []
                boxed = {vid for vid, o in zip(around.ids, overlap, strict=True) if o}
                now = boxed | {c.victim if c.collider == ego_id else c.collider for c in sumo_coll}
                for vid in sorted(now - ego_pairs):
                    kinds = sorted({c.kind for c in sumo_coll if vid in (c.collider, c.victim)})
                    collision_events.append(
                        {
                            "time_s": round(t, 6),
                            "other": vid,
                            "sumo_types": kinds,
                            "box_overlap": vid in boxed,
                        }
                    )
                ego_pairs = now
                s_of = dict(zip(around.ids, record.around_s_m, strict=True))
                events.poll(sumo, t, record.s_m, s_of)
                for cb in callbacks:
                    cb.on_step(record)
                if record.s_m > run.centerline.length_m - 5.0:
                    end_reason = "end_of_road"
                    break
                if not (
                    run.road.y_lower_m - OFF_ROAD_MARGIN_M
                    <= record.d_m
                    <= run.road.y_upper_m + OFF_ROAD_MARGIN_M
                ):
                    end_reason = "left_road"  # the ego's centre is off the carriageway
                    break
            summary["min_ttc_s"] = sumo.min_ttc_s(ego_id) if seen_ego else None
            if not seen_ego:
                raise UserError(
                    f"scenario '{sc.name}': key 'ego.id': vehicle {ego_id!r} never departed "
                    "(not in the route files, or departs after the end)"
                )
        except UserError:
            end_reason = "user_error"
            raise
        except Exception as exc:
            end_reason = f"error: {type(exc).__name__}: {exc}"
            raise
        finally:
            if bar is not None:
                bar.close()
            sumo.close()
            summary.update(
                {
                    "steps": metrics.steps,
                    "sim_time_s": round(sim_time, 9),
                    "wall_time_s": round(time.perf_counter() - wall0, 3),
                    "collisions": len(collision_events),
                    "collision_events": collision_events,
                    "max_lateral_deviation_m": metrics.max_lat_dev_m,
                    "max_abs_yaw_deg": metrics.max_abs_yaw_deg,
                    "max_abs_sideslip_deg": metrics.max_abs_sideslip_deg,
                    "max_abs_steer_deg": metrics.max_abs_steer_deg,
                    "steer_saturated_s": round(metrics.steer_saturated_s, 9),
                    "min_speed_mps": None if metrics.steps == 0 else metrics.min_speed_mps,
                    "emergence_times_s": [round(e.time_s, 6) for e in perception.events],
                    "emergence_vehicles": [e.vehicle_id for e in perception.events],
                    "local_minimum": metrics.local_minimum,
                    "local_minimum_first_s": metrics.local_minimum_first_s,
                    "rss_violation_s": round(metrics.rss_violation_s, 9),
                    "events_fired": events.fired,
                    "end_reason": end_reason,
                }
            )
            summary.setdefault("min_ttc_s", None)
            summary.setdefault("sumo_version", None)
            for cb in callbacks:
                cb.on_end(summary)
            (out / "summary.json").write_text(
                json.dumps(summary, indent=2) + "\n", encoding="utf-8"
            )
        return summary

    # ------------------------------------------------------------------------------------
    def _take_control(
        self, sumo: SumoAdapter, run: Run, controller: TrackingController
    ) -> dynamics.BicycleState:
        sc, veh = self.scenario, self.planners.vehicle
        ego = sc.ego.id
        sumo.take_control(ego)
        sumo.subscribe_around(ego, sc.sensor.range_m + 50.0)
        run.centerline = frames.Centerline(sumo.route_lane0_shape(ego))
        n_lanes, width = sumo.lane_layout(ego)
        run.road = RoadGeometry(
            y_lower_m=-0.5 * width,
            y_upper_m=(n_lanes - 0.5) * width,
            lane_width_m=width,
            speed_limit_mps=sumo.speed_limit_mps(ego),
        )
        x_fb, y_fb, yaw, speed = sumo.ego_pose(ego)
        x, y = frames.front_bumper_to_cog(x_fb, y_fb, yaw, veh.dist_cog_to_front_bumper_m)
        controller.reset(0.0)
        return dynamics.BicycleState(float(x), float(y), yaw, max(speed, 0.0))

    def _control_step(
        self,
        sumo: SumoAdapter,
        t: float,
        dt: float,
        state: dynamics.BicycleState,
        around: VehicleBatch,
        perception: Perception,
        planner: Planner,
        controller: TrackingController,
        run: Run,
        veh: dynamics.BicycleParams,
    ) -> tuple[dynamics.BicycleState, StepRecord]:
        sc = self.scenario
        line, road = run.centerline, run.road
        assert line is not None and road is not None  # set in _take_control
        # Ego in the road frame (Frenet along lane 0's centre line).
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
        ego_box = _ego_box(state, veh)
        # Others in the road frame.
        s_o, d_o, h_o = _road_state(line, around.x_m, around.y_m)
        vx_w, vy_w = around.velocity_xy()
        c, s = np.cos(h_o), np.sin(h_o)
        vs = vx_w * c + vy_w * s
        vd = -vx_w * s + vy_w * c
        # Ground-truth RSS check (for the metric and for clearing the EMERGED label).
        if len(around):
            gt = rss.rss_state(
                s_e,
                ego_rf.road_vx_mps,
                d_e,
                ego_rf.road_vy_mps,
                s_o,
                np.maximum(vs, 0.0),
                d_o,
                vd,
                ego_length_m=veh.length_m,
                ego_width_m=veh.width_m,
                ob_length_m=around.length_m,
                ob_width_m=around.width_m,
                params=self.planners.planner_config.rss
                if self.planners.planner_config
                else rss.DEFAULT_RSS_PARAMS,
            )
            violation = np.asarray(gt.violation, bool)
        else:
            violation = np.zeros(0, bool)
        cy, sy = math.cos(state.yaw_rad), math.sin(state.yaw_rad)
        mx, my = sc.sensor.mount_x_m, sc.sensor.mount_y_m
        sensor_xy = np.array([state.x_m + mx * cy - my * sy, state.y_m + mx * sy + my * cy])
        frame = perception.update(
            t, sensor_xy, state.yaw_rad, around.ids, around.boxes(), ~violation
        )
        seen = frame.perceived_mask
        idx = np.flatnonzero(seen)
        obstacles = PerceivedObstacles(
            ids=tuple(around.ids[i] for i in idx),
            x_m=s_o[idx],
            y_m=d_o[idx],
            vx_mps=vs[idx],
            vy_mps=vd[idx],
            length_m=around.length_m[idx],
            width_m=around.width_m[idx],
            labels=frame.labels[idx],
        )
        road_now = RoadGeometry(
            y_lower_m=road.y_lower_m,
            y_upper_m=road.y_upper_m,
            lane_width_m=road.lane_width_m,
            speed_limit_mps=road.speed_limit_mps,
            curvature_1pm=float(line.curvature_at(s_e)),
        )
        plan = planner.plan(PlannerInput(t, ego_rf, obstacles, road_now))
        p = plan.path
        px, py, ph = line.to_world(p.x_m, p.y_m)
        path_xy = np.stack([px, py], -1)
        u = controller.command(
            state, path_xy, np.asarray(ph) + p.yaw_rad, max(plan.speed_ref_mps, 0.0), dt
        )
        new_state = dynamics.step(state, u, dt, veh)
        # Where SUMO will see the ego at t + dt.
        sumo.place_ego(
            sc.ego.id,
            new_state.x_m,
            new_state.y_m,
            new_state.yaw_rad,
            new_state.vx_mps,
            veh.dist_cog_to_front_bumper_m,
        )
        d = plan.diagnostics
        diag = controller.diagnostics
        lane = road.lane_index(d_e)
        row = (
            round(t, 6),
            state.x_m,
            state.y_m,
            math.degrees(state.yaw_rad),
            math.degrees(state.sideslip_rad),
            math.degrees(state.yaw_rate_rps),
            math.degrees(u.steer_rad),
            state.vx_mps,
            plan.speed_ref_mps,
            u.accel_mps2,
            d.fx,
            d.fy,
            d.alpha1,
            d.alpha2,
            frame.occluded_count,
            frame.emerged_count,
            lane,
            s_e,
            d_e,
            math.degrees(yaw_rel),
            d.force_attractive_x,
            d.force_edge_y,
            d.force_divider_y,
            d.force_obstacles_x,
            d.force_obstacles_y,
            d.accel_des_mps2,
            int(d.local_minimum),
            int(violation.any()),
            len(idx),
            diag.cross_track_error_m,
        )
        record = StepRecord(
            time_s=t,
            ego=state,
            ego_box=ego_box,
            steer_rad=u.steer_rad,
            accel_mps2=u.accel_mps2,
            around=around,
            perception=frame,
            plan=plan,
            path_xy=path_xy,
            s_m=s_e,
            d_m=d_e,
            yaw_rel_rad=yaw_rel,
            lane_index=lane,
            rss_violation=bool(violation.any()),
            sensor_xy=sensor_xy,
            row=row,
            around_s_m=s_o,
            around_d_m=d_o,
        )
        return new_state, record


@dataclass(frozen=True)
class RunJob:
    """One run to carry out in a process of its own (picklable).

    ``planner`` is a ``--planner`` spec resolved in the child; ``callbacks`` are picklable
    factories (e.g. classes) of :class:`RunCallback`, whose :meth:`RunCallback.result` values
    come back with the summary.
    """

    scenario: Scenario
    planner: str
    out_dir: Path
    seed: int | None = None
    end_s: float | None = None
    fcd_path: Path | None = None
    callbacks: tuple[Callable[[], RunCallback], ...] = ()
    base_dir: Path | None = None


def run_job(job: RunJob) -> tuple[dict[str, Any], list[Any]]:
    """Carry out ``job`` in this process (a fresh one: libsumo runs one simulation each)."""
    from oapp_sumo.config.parameter_sets import resolve_planner

    callbacks = [make() for make in job.callbacks]
    summary = Simulation(
        job.scenario,
        resolve_planner(job.planner, job.base_dir),
        job.out_dir,
        seed=job.seed,
        end_s=job.end_s,
        fcd_path=job.fcd_path,
        callbacks=callbacks,
        progress=False,
    ).run()
    return summary, [cb.result() for cb in callbacks]


def run_isolated(job: RunJob) -> tuple[dict[str, Any], list[Any]]:
    """Run ``job`` in a fresh (spawned) process and return its summary and callback results.

    libsumo runs one simulation per process, and with the SSM device a second ``start()`` in
    the same process crashes SUMO 1.28; so every run beyond the first of a process goes
    through here. A failed run raises :class:`oapp_sumo.exec.pool.TaskError`.
    """
    from oapp_sumo.exec.pool import run_one

    return run_one(run_job, job)
