"""The co-simulation loop: SUMO traffic, perception, planner, tracking controller, dynamics.

:meth:`Simulation.run` owns the loop. Per SUMO step (state time ``t``):

1. **observe** -- read the vehicles around the ego (one context subscription);
2. **plan, control, propagate** -- :func:`oapp_sumo.sim.step.ego_step` (no SUMO in it):
   perception labels, the planner on what the ego perceives, the tracking controller and
   the dynamic bicycle over the step;
3. **step SUMO** -- place the ego for ``t + dt`` with ``moveToXY``; the actors act
   (scripted events, study traffic);
4. **record** -- collisions, then every callback (trace, metrics, recorders) observes.

Frames: the world frame is SUMO's x/y with headings in radians counter-clockwise from +x;
the road frame (for the planner) is Frenet along the smoothed reference line of the ego's
route (:mod:`oapp_sumo.sim.road_model`; ``s`` along, ``d`` positive to the left, the centre
of the lane the ego departs in at ``d = 0``).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from oapp_sumo.config.loader import UserError, to_plain
from oapp_sumo.config.parameter_sets import PlannerSet
from oapp_sumo.config.scenario import DEFAULT_OFF_ROAD_END_M, SUMO_MAX_SEED, Scenario
from oapp_sumo.core import dynamics, frames
from oapp_sumo.core.control import TrackingController
from oapp_sumo.core.occlusion import SensorParams
from oapp_sumo.core.perception import Perception
from oapp_sumo.core.potential import RoadGeometry
from oapp_sumo.sim.callbacks import Actor, CollisionMonitor, Metrics, RunCallback
from oapp_sumo.sim.departures import DepartureWatch
from oapp_sumo.sim.emergence import EmergenceAnalysis
from oapp_sumo.sim.events import EventScheduler
from oapp_sumo.sim.faults import PlannerError
from oapp_sumo.sim.interrupt import RunInterrupted, interrupt_handlers
from oapp_sumo.sim.jobs import RunJob
from oapp_sumo.sim.outputs import reserve, write_reserved
from oapp_sumo.sim.recording import PlannerFallbacks, TraceWriter
from oapp_sumo.sim.road_model import RouteRoad, lane_problem, road_cache_dir, route_view
from oapp_sumo.sim.step import EgoSetup, StepRecord, ego_step
from oapp_sumo.sim.sumo_adapter import SumoAdapter, sumo_message
from oapp_sumo.sim.sumo_cli import check_fcd_path, sumo_arguments
from oapp_sumo.sim.sumo_files import network_file
from oapp_sumo.sim.timing import StepTimer

#: [m] how far the ego's centre may be beyond an outer edge line before the run ends
#: with ``end_reason = "left_road"`` by default (``ego.off_road_end_m``; half a car width: the
#: car is then mostly off the road). Whatever the scenario says, the first step at which the
#: ego is this far off is ``left_road_at_s`` in ``summary.json``.
OFF_ROAD_MARGIN_M = DEFAULT_OFF_ROAD_END_M
#: [m] the run ends with ``end_of_route`` this close to the end of the route
END_OF_ROAD_M = 5.0
#: [m] an ego that SUMO lets arrive this close to the end of its route finished it
ARRIVAL_M = 30.0


@dataclass
class Run:
    """State of one run while it goes (what callbacks and actors may look at)."""

    scenario: Scenario
    planners: PlannerSet
    seed: int
    end_s: float
    out_dir: Path
    sumo_args: list[str]
    sumo: SumoAdapter | None = None
    #: the road model of the ego's route, its reference line and the cross-section where
    #: the ego came under control
    road_model: RouteRoad | None = None
    centerline: frames.Centerline | None = None
    road: RoadGeometry | None = None
    #: [m] the ego's road-frame offset when it came under control
    start_d_m: float | None = None


def _off_road(record: StepRecord, margin_m: float) -> bool:
    """The ego's centre is more than ``margin_m`` [m] beyond the carriageway's outer edges."""
    road = record.road
    return not (road.y_lower_m - margin_m <= record.d_m <= road.y_upper_m + margin_m)


def _end_reason(record: StepRecord, run: Run, margin_m: float) -> str | None:
    """Why the run ends after this step, or None (``margin_m``: ``ego.off_road_end_m``, inf
    for null)."""
    assert run.centerline is not None
    if record.s_m > run.centerline.length_m - END_OF_ROAD_M:
        return "end_of_route"
    if _off_road(record, margin_m):
        return "left_road"  # the ego's centre is off the carriageway
    return None


class Simulation:
    """One co-simulation run: build with a scenario and a planner set, then :meth:`run`.

    ``callbacks`` observe (:class:`~oapp_sumo.sim.callbacks.RunCallback`); ``actors``
    change the simulation (:class:`~oapp_sumo.sim.callbacks.Actor`) and act, in their order,
    after the scenario's own events and before any callback sees the step.
    """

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
        actors: Sequence[Actor] = (),
        progress: bool = True,
        backend: str = "libsumo",
        gui_delay_ms: int = 0,
        timeout_s: float | None = None,
        step_timer: StepTimer | None = None,
    ) -> None:
        if fcd_path is not None:
            check_fcd_path(fcd_path)
        self.scenario = scenario
        self.planners = planners
        self.seed = scenario.seed if seed is None else seed
        if not 0 <= self.seed <= SUMO_MAX_SEED:
            raise UserError(
                f"--seed: value {self.seed} is not allowed; expected an integer in "
                f"[0, {SUMO_MAX_SEED}] (SUMO's --seed)"
            )
        self.end_s = scenario.duration_s if end_s is None else end_s
        if not (math.isfinite(self.end_s) and self.end_s >= scenario.step_length_s):
            raise UserError(
                f"--end: value {self.end_s} is not allowed; expected seconds >= the step length "
                f"({scenario.step_length_s} s)"
            )
        if timeout_s is not None and not (math.isfinite(timeout_s) and timeout_s > 0):
            raise UserError(f"--timeout: value {timeout_s} is not allowed; expected seconds > 0")
        #: [s] wall time after which the run ends with ``end_reason = "timeout"`` (or None)
        self.timeout_s = timeout_s
        self.out_dir = Path(out_dir)
        self.fcd_path = fcd_path
        self.extra_callbacks = list(callbacks)
        self.extra_actors = list(actors)
        self.progress = progress
        #: the SumoAdapter backend: "libsumo" (headless) or "traci" (sumo-gui)
        self.backend = backend
        self.gui_delay_ms = gui_delay_ms
        #: times each phase of every controlled step (benchmarks), or None
        self.step_timer = step_timer

    # ------------------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Run to the end; writes summary.json, trace.csv and config.yaml into out_dir."""
        sc, ps = self.scenario, self.planners
        self.out_dir.mkdir(parents=True, exist_ok=True)
        reserve(self.out_dir / "summary.json")  # a disk that fills up still takes it
        run = Run(sc, ps, self.seed, self.end_s, self.out_dir, self._arguments())
        dt = sc.step_length_s
        metrics = Metrics(step_s=dt, steer_limit_rad=ps.controller.steer_max_rad)
        events = EventScheduler(sc.events)
        emergences = EmergenceAnalysis()
        callbacks = [
            TraceWriter(self.out_dir / "trace.csv"),
            metrics,
            PlannerFallbacks(),
            emergences,
            *self.extra_callbacks,
        ]
        actors: list[Actor] = [events, DepartureWatch(), *self.extra_actors]
        perception = Perception(
            SensorParams(range_m=sc.sensor.range_m, fov_rad=math.radians(sc.sensor.fov_deg)),
            ps.perception,
        )
        planner = ps.make_planner()
        planner.reset()
        controller = TrackingController(ps.controller, ps.vehicle)
        collisions = CollisionMonitor(sc.ego.id, ps.rss)
        summary: dict[str, Any] = {"planner": ps.name, "scenario": sc.name, "seed": self.seed}
        wall0, sim_time, end_reason, last_s_m = time.perf_counter(), 0.0, "end_time", 0.0
        off_road_m = math.inf if sc.ego.off_road_end_m is None else sc.ego.off_road_end_m
        #: [s] the first step at which the ego is (or its next pose would be) more than
        #: OFF_ROAD_MARGIN_M beyond the road's edge, whether or not that ends the run
        left_road_at_s: float | None = None
        left_road_s_m = math.nan  # [m] the ego's s there
        #: [m] the largest lateral deviation up to and including that step (None: not yet)
        on_road_dev_m: float | None = None
        state: dynamics.BicycleState | None = None
        road_model: RouteRoad | None = None
        run.sumo = sumo = SumoAdapter(self.backend, gui_delay_ms=self.gui_delay_ms)
        bar = None
        restore_handlers = interrupt_handlers()
        try:
            self._start(sumo, run.sumo_args)
            summary["sumo_version"] = sumo.version
            if abs(sumo.step_length_s() - dt) > 1e-9:  # a form of configuration we misread
                raise UserError(
                    f"scenario '{sc.name}': SUMO steps {sumo.step_length_s()} s, not the "
                    f"{dt} s read from its configuration; give the step length in the scenario"
                )
            bar = self._progress_bar(round(self.end_s / dt))
            timer = self.step_timer
            for _ in range(round(self.end_s / dt)):
                if self.timeout_s is not None and time.perf_counter() - wall0 > self.timeout_s:
                    end_reason = "timeout"
                    break
                if timer is not None:
                    timer.start()
                t = sumo.step() - dt  # the state after the step belongs to t (as in FCD)
                if timer is not None:
                    timer.lap("sumo_step")
                sim_time = t + dt
                if bar is not None:
                    bar.update(1)
                if state is None:  # waiting for the ego to depart
                    if not sumo.has_vehicle(sc.ego.id):
                        if sumo.min_expected() == 0:
                            end_reason = "ego_never_departed"
                            break
                        for actor in actors:
                            actor.before_ego(run, t)
                        continue
                    state, road_model, setup = self._take_control(sumo, run, controller)
                    for cb in (*actors, *callbacks):
                        cb.on_start(run)
                elif not sumo.ego_running(sc.ego.id):  # SUMO let it arrive, or removed it
                    near_end = last_s_m > run.centerline.length_m - ARRIVAL_M
                    end_reason = "end_of_route" if near_end else "ego_left"
                    break
                sumo_collisions = sumo.collisions()
                around = sumo.read_around(sc.ego.id)  # observe
                if timer is not None:
                    timer.lap("read")
                state, record = ego_step(  # plan, control, propagate
                    t,
                    dt,
                    state,
                    around,
                    road_model,
                    setup,
                    perception,
                    planner,
                    controller,
                    timer=timer,
                )
                last_s_m = record.s_m
                s_next, d_next = road_model.locate(state.x_m, state.y_m)
                problem = lane_problem(road_model, s_next, d_next, off_road_m)
                if left_road_at_s is None:
                    near = (
                        problem
                        if off_road_m == OFF_ROAD_MARGIN_M
                        else lane_problem(road_model, s_next, d_next, OFF_ROAD_MARGIN_M)
                    )
                    if near == "left_road" or _off_road(record, OFF_ROAD_MARGIN_M):
                        left_road_at_s, left_road_s_m = record.time_s, record.s_m
                # SUMO can crash on a disallowed lane: never go there; off the road, moveToXY
                # (keepRoute 2) places the ego off the network as far as off_road_end_m allows
                if problem is None:
                    sumo.place_ego(sc.ego.id, state, ps.vehicle.dist_cog_to_front_bumper_m)
                if timer is not None:
                    timer.lap("move")
                for actor in actors:
                    actor.act(run, record)
                if timer is not None:
                    timer.lap("actors")
                collisions.update(record, sumo_collisions)
                for cb in callbacks:  # record
                    cb.on_step(record)
                if left_road_at_s is not None and on_road_dev_m is None:
                    on_road_dev_m = metrics.max_lat_dev_m  # where a 0.9 m end would stop
                if timer is not None:
                    timer.lap("record")
                    timer.commit()
                reason = problem or _end_reason(record, run, off_road_m)
                if reason is not None:
                    end_reason = reason
                    break
            summary["min_ttc_s"] = sumo.min_ttc_s(sc.ego.id) if state is not None else None
            if state is None and end_reason != "timeout":
                end_reason = "ego_never_departed"
                raise UserError(
                    f"scenario '{sc.name}': key 'ego.id': vehicle {sc.ego.id!r} never departed "
                    "(not in the route files, or departs after the end)"
                )
        except UserError:
            if end_reason != "ego_never_departed":
                end_reason = "user_error"
            raise
        except PlannerError as exc:  # the planner's failure: the summary says it
            end_reason = f"planner_error: {exc}"
            raise
        except Exception as exc:
            end_reason = f"error: {type(exc).__name__}: {exc}"
            raise
        except (KeyboardInterrupt, RunInterrupted):
            end_reason = "interrupted"
            raise
        except SystemExit as exc:  # sys.exit() in a planner or callback: not a finished run
            what = f"SystemExit({exc.code!r}) raised during the run"
            end_reason = f"error: {what}"
            raise RuntimeError(what) from exc
        except BaseException as exc:
            end_reason = f"error: {type(exc).__name__}: {exc}"
            raise
        finally:
            try:
                if bar is not None:
                    bar.close()
                sumo.close()
                summary.update(
                    {
                        "steps": metrics.steps,
                        "sim_time_s": round(sim_time, 9),
                        "wall_time_s": round(time.perf_counter() - wall0, 3),
                        "collisions": len(collisions.events),
                        "collisions_at_fault": collisions.at_fault(),
                        "collision_blame": collisions.blame_counts(),
                        "collision_events": collisions.events,
                        **metrics.values(),
                        "emergence_times_s": [round(e.time_s, 6) for e in perception.events],
                        "emergence_vehicles": [e.vehicle_id for e in perception.events],
                        "emergence_events": emergences.values(),
                        "max_lateral_deviation_on_road_m": metrics.max_lat_dev_m
                        if on_road_dev_m is None
                        else on_road_dev_m,
                        "left_road_at_s": None
                        if left_road_at_s is None
                        else round(left_road_at_s, 6),
                        "lane_jumps_before_leaving_road": _jumps_before(road_model, left_road_s_m),
                        "local_minimum": metrics.local_minimum,
                        "local_minimum_first_s": metrics.local_minimum_first_s,
                        "rss_violation_s": round(metrics.rss_violation_s, 9),
                        "events_fired": events.fired,
                        "end_reason": end_reason,
                    }
                )
                summary.setdefault("min_ttc_s", None)
                summary.setdefault("sumo_version", None)
                for cb in (*callbacks, *actors):
                    cb.on_end(summary)
                write_reserved(self.out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
            finally:
                restore_handlers()
        return summary

    # ------------------------------------------------------------------------------------
    def _arguments(self) -> list[str]:
        """SUMO's arguments, written with the resolved configuration into ``config.yaml``."""
        args = sumo_arguments(self.scenario, self.seed, self.out_dir, self.fcd_path)
        (self.out_dir / "config.yaml").write_text(
            yaml.safe_dump(
                {
                    "scenario": to_plain(self.scenario),
                    "seed": self.seed,
                    "end_s": self.end_s,
                    "planner": self.planners.resolved(),
                    "sumo_args": args,
                    "fcd": str(self.fcd_path) if self.fcd_path else None,
                },
                sort_keys=False,
            ),
            encoding="utf-8",
        )
        return args

    def _progress_bar(self, n_steps: int) -> Any:
        if not self.progress:
            return None
        from tqdm import tqdm

        name = f"{self.scenario.name} {self.planners.name}"
        return tqdm(total=n_steps, unit="step", delay=2.0, leave=False, desc=name)

    @staticmethod
    def _start(sumo: SumoAdapter, args: list[str]) -> None:
        try:
            sumo.start(args)
        except UserError:
            raise
        except Exception as exc:  # SUMO refused its inputs: a user error
            raise UserError(f"SUMO did not start: {sumo_message(exc)}") from None

    def _take_control(
        self, sumo: SumoAdapter, run: Run, controller: TrackingController
    ) -> tuple[dynamics.BicycleState, RouteRoad, EgoSetup]:
        """Take the ego over from SUMO: its state (CoG), the road model of its route and
        what stays fixed for the run."""
        sc, ps = self.scenario, self.planners
        ego = sc.ego.id
        sumo.take_control(ego)
        sumo.subscribe_around(ego, sc.sensor.range_m + 50.0)
        route = sumo.route_edges(ego)
        road_model = RouteRoad.from_net(
            network_file(sc.network, sc.sumocfg),
            route,
            vclass=sumo.vehicle_class(ego),
            depart_lane=sumo.lane_index(ego),
            cache_dir=road_cache_dir(),
        )
        state = sumo.ego_state(ego, ps.vehicle.dist_cog_to_front_bumper_m)
        s0, d0 = road_model.locate(state.x_m, state.y_m)
        run.road_model = road_model
        run.centerline = road_model.reference
        run.road = route_view(road_model, float(s0), float(d0), state.vx_mps, 0.0).here
        run.start_d_m = float(d0)
        controller.reset(0.0)
        cfg = ps.planner_config
        horizon = cfg.horizon_s if cfg is not None else 2.0
        lat = cfg.max_lateral_accel_mps2 if cfg is not None else None
        setup = EgoSetup(
            ps.vehicle,
            (sc.sensor.mount_x_m, sc.sensor.mount_y_m),
            ps.rss,
            speed_factor=sumo.speed_factor(ego),
            max_speed_mps=sumo.max_speed_mps(ego),
            horizon_s=horizon,
            curve_lat_accel_mps2=lat or EgoSetup.curve_lat_accel_mps2,
        )
        return state, road_model, setup


#: [m] how far before (after) the place the ego left the road a lane jump is reported
JUMP_BEFORE_M, JUMP_AFTER_M = 150.0, 10.0


def _jumps_before(road_model: RouteRoad | None, s_m: float) -> list[dict[str, Any]]:
    """The network's lane jumps (:class:`~oapp_sumo.core.route_road.LaneJump`) just before
    ``s_m`` [m], where the ego left the road (nearest first; none if it did not)."""
    if road_model is None or not math.isfinite(s_m):
        return []
    near = [j for j in road_model.lane_jumps if -JUMP_AFTER_M <= s_m - j.s_m <= JUMP_BEFORE_M]
    return [
        {
            "from_lane": j.from_id,
            "to_lane": j.to_id,
            "sideways_m": round(j.sideways_m, 3),
            "length_m": round(j.length_m, 3),
            "before_m": round(s_m - j.s_m, 3),
        }
        for j in sorted(near, key=lambda j: abs(s_m - j.s_m))
    ]


def run_job(job: RunJob) -> tuple[dict[str, Any], list[Any]]:
    """Carry out ``job`` in this process (a fresh one: libsumo runs one simulation each)."""
    from oapp_sumo.config.parameter_sets import resolve_planner

    callbacks = [make() for make in job.callbacks]
    actors = [make() for make in job.actors]
    summary = Simulation(
        job.scenario,
        resolve_planner(job.planner, job.base_dir),
        job.out_dir,
        seed=job.seed,
        end_s=job.end_s,
        fcd_path=job.fcd_path,
        callbacks=callbacks,
        actors=actors,
        progress=job.progress,
        timeout_s=job.timeout_s,
    ).run()
    return summary, [cb.result() for cb in (*callbacks, *actors)]


def run_isolated(job: RunJob) -> tuple[dict[str, Any], list[Any]]:
    """Run ``job`` in a fresh process and return its summary and callback results (a new
    interpreter once this process has started a simulation: see exec.pool).

    libsumo runs one simulation per process, and with the SSM device a second ``start()`` in
    the same process crashes SUMO 1.28; so every run beyond the first of a process goes
    through here. A failed run raises :class:`oapp_sumo.exec.pool.TaskError`.
    """
    from oapp_sumo.exec.pool import run_one

    return run_one(run_job, job)
