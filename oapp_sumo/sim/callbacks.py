"""What hangs off the loop: callbacks that observe, actors that change the simulation.

A :class:`RunCallback` only reads (records, metrics, plots); it never calls SUMO to change
anything. An :class:`Actor` changes the simulation (scripted events, traffic that enters or
changes lanes): the loop calls every actor before any callback sees the step, so what the
callbacks record is the step as it was planned. Both have no-op defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from oapp_sumo.sim.step import StepRecord

if TYPE_CHECKING:
    from oapp_sumo.sim.runner import Run
    from oapp_sumo.sim.sumo_adapter import Collision


class RunCallback:
    """Observes the run; subclass and override what you need (defaults do nothing)."""

    def on_start(self, run: Run) -> None:
        """Called once the ego is under control."""

    def on_step(self, record: StepRecord) -> None:
        """Called after every controlled step."""

    def on_end(self, summary: dict[str, Any]) -> None:
        """Called with the summary, also after an error."""

    def result(self) -> Any:
        """What the callback hands back from an isolated run (picklable; default None)."""
        return None


class Actor(RunCallback):
    """Changes the simulation through ``run.sumo``; called before the callbacks each step."""

    def before_ego(self, run: Run, time_s: float) -> None:
        """Called after every step before the ego departs (``run.sumo`` is running)."""

    def act(self, run: Run, record: StepRecord) -> None:
        """Called after every controlled step, once the ego has been placed for the next."""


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
    rss_violation_ahead_s: float = 0.0
    local_minimum: bool = False
    local_minimum_first_s: float | None = None
    first_s_m: float | None = None
    last_s_m: float = 0.0

    def on_start(self, run: Run) -> None:
        assert run.road is not None and run.start_d_m is not None
        lane0 = run.road.lane_index(run.start_d_m)
        self.start_lane_center_d_m = float(run.road.lane_centers_y_m[lane0])

    def on_step(self, r: StepRecord) -> None:
        self.steps += 1
        if self.first_s_m is None:
            self.first_s_m = r.s_m
        self.last_s_m = r.s_m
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
            ahead = r.around_s_m > r.s_m  # the ego is the rear car: its duty to keep the gap
            if bool(np.any(np.asarray(r.around_rss.violation) & ahead)):
                self.rss_violation_ahead_s += self.step_s
        if r.plan.diagnostics.local_minimum and not self.local_minimum:
            self.local_minimum = True
            self.local_minimum_first_s = r.time_s

    def values(self) -> dict[str, Any]:
        """The metrics as ``summary.json`` keys."""
        return {
            "max_lateral_deviation_m": self.max_lat_dev_m,
            "max_abs_yaw_deg": self.max_abs_yaw_deg,
            "max_abs_sideslip_deg": self.max_abs_sideslip_deg,
            "max_abs_steer_deg": self.max_abs_steer_deg,
            "steer_saturated_s": round(self.steer_saturated_s, 9),
            "min_speed_mps": None if self.steps == 0 else self.min_speed_mps,
            "distance_m": 0.0 if self.first_s_m is None else self.last_s_m - self.first_s_m,
            "rss_violation_ahead_s": round(self.rss_violation_ahead_s, 9),
        }


class _States:
    """One step's road-frame states and RSS flags of the vehicles around, kept as arrays.

    :meth:`get` builds a vehicle's ``(ego, other, lon_unsafe, lat_unsafe)`` when it is asked
    for (a collision, a blame time), from the same numbers as building every vehicle's
    :class:`oapp_sumo.core.blame.CarState` each step would (which most steps never read).
    """

    def __init__(
        self,
        me: Any,
        ids: Any,
        cols: tuple[np.ndarray, ...],
        road_v_mps: tuple[float, float],
        flags: tuple[np.ndarray, np.ndarray],
    ) -> None:
        self.me = me
        self._index = {vid: i for i, vid in enumerate(ids)}  # the last of equal ids wins
        self._cols = cols  # s, d, relative vx, relative vy, length, width (copies)
        self._road_v = road_v_mps
        self.lon, self.lat = flags

    def other(self, i: int) -> Any:
        """Vehicle ``i``'s CarState."""
        from oapp_sumo.core.blame import CarState

        s, d, rvx, rvy, length, width = self._cols
        return CarState(
            float(s[i]),
            float(d[i]),
            float(rvx[i]) + self._road_v[0],
            float(rvy[i]) + self._road_v[1],
            float(length[i]),
            float(width[i]),
        )

    def get(self, vid: str) -> tuple[Any, Any, bool, bool] | None:
        """``(ego, other, lon_unsafe, lat_unsafe)`` of vehicle ``vid``, None if not around."""
        i = self._index.get(vid)
        if i is None:
            return None
        return self.me, self.other(i), bool(self.lon[i]), bool(self.lat[i])

    def flags(self, vid: str) -> tuple[bool, bool] | None:
        """``(lon_unsafe, lat_unsafe)`` of vehicle ``vid``, None if not around."""
        i = self._index.get(vid)
        return None if i is None else (bool(self.lon[i]), bool(self.lat[i]))


_NO_STATES = _States(None, (), (), (0.0, 0.0), (np.zeros(0, bool), np.zeros(0, bool)))


class CollisionMonitor:
    """The ego's collisions: our oriented-box check plus SUMO's lane-based one, each with its
    RSS blame (:func:`oapp_sumo.core.blame.collision_blame`).

    One event per onset: a pair that keeps overlapping is one collision. The blame is judged
    from the two cars' states at the step before contact and at the blame time, the first
    step of the RSS violation between them that led to it (tracked per vehicle).
    """

    def __init__(self, ego_id: str, rss_params: Any = None) -> None:
        from oapp_sumo.core.rss import DEFAULT_RSS_PARAMS

        self.ego_id = ego_id
        self.rss_params = rss_params or DEFAULT_RSS_PARAMS
        self.events: list[dict[str, Any]] = []
        self._pairs: set[str] = set()  # vehicles overlapping the ego at the previous step
        #: per vehicle: (ego, other) road-frame states and (lon_unsafe, lat_unsafe) last step
        self._last: _States = _NO_STATES
        self._onsets: dict[str, Any] = {}  # per vehicle in RSS violation: its blame time

    def update(self, record: StepRecord, sumo_collisions: list[Collision]) -> None:
        """Add the collisions that start at this step."""
        from oapp_sumo.core.blame import collision_blame
        from oapp_sumo.core.geometry import boxes_overlap

        around, ego = record.around, self.ego_id
        mine = [c for c in sumo_collisions if ego in (c.collider, c.victim)]
        if len(around):
            overlap = boxes_overlap(record.ego_box, around.boxes())
            boxed = {around.ids[i] for i in np.flatnonzero(overlap).tolist()}
        else:
            boxed = set()
        now = boxed | {c.victim if c.collider == ego else c.collider for c in mine}
        last = self._last
        current = self._track(record)
        for vid in sorted(now - self._pairs):
            kinds = sorted({c.kind for c in mine if vid in (c.collider, c.victim)})
            event: dict[str, Any] = {
                "time_s": round(record.time_s, 6),
                "other": vid,
                "sumo_types": kinds,
                "box_overlap": vid in boxed,
            }
            before = last.get(vid) or current.get(vid)  # just before contact (or at it)
            if before is None:  # SUMO's collision with a car we do not see: no states
                event.update(blame=None, face=None, at_fault=None, ego_at_fault=None)
            else:
                b = collision_blame(before[0], before[1], self._onsets.get(vid), self.rss_params)
                event.update(
                    blame=b.label, face=b.face, at_fault=b.fault, ego_at_fault=b.ego_at_fault
                )
            self.events.append(event)
        self._pairs = now
        self._last = current

    def at_fault(self) -> int:
        """How many of the collisions are the ego's fault (RSS blame ``ego`` or ``both``)."""
        return sum(bool(e["ego_at_fault"]) for e in self.events)

    def blame_counts(self) -> dict[str, int]:
        """The collisions per blame label (``unknown``: a car never seen, no states)."""
        counts: dict[str, int] = {}
        for e in self.events:
            label = e["blame"] or "unknown"
            counts[label] = counts.get(label, 0) + 1
        return dict(sorted(counts.items()))

    def _track(self, record: StepRecord) -> _States:
        """This step's states and RSS flags per vehicle; start or end their blame times."""
        from oapp_sumo.core.blame import CarState, Onset

        around = record.around
        if not len(around):
            self._onsets.clear()
            return _NO_STATES
        e, yaw_rel = record.ego, record.yaw_rel_rad
        c, s = math.cos(yaw_rel), math.sin(yaw_rel)
        road_vx = max(e.vx_mps * c - e.vy_mps * s, 0.0)  # as EgoState.road_vx_mps
        road_vy = e.vx_mps * s + e.vy_mps * c
        box = record.ego_box
        off = (box[0] - e.x_m) * math.cos(e.yaw_rad) + (box[1] - e.y_m) * math.sin(e.yaw_rad)
        me = CarState(
            record.s_m + off * c,
            record.d_m + off * s,
            road_vx,
            road_vy,
            float(box[2]),
            float(box[3]),
        )
        gt, rel = record.around_rss, record.around_rel_v_mps
        cols = (
            np.array(record.around_s_m, dtype=float),
            np.array(record.around_d_m, dtype=float),
            np.array(rel[:, 0], dtype=float),
            np.array(rel[:, 1], dtype=float),
            np.array(around.length_m, dtype=float),
            np.array(around.width_m, dtype=float),
        )
        lon = np.array(gt.lon_unsafe, dtype=bool)
        lat = np.array(gt.lat_unsafe, dtype=bool)
        states = _States(me, around.ids, cols, (road_vx, road_vy), (lon, lat))
        onsets: dict[str, Any] = {}
        ids = around.ids
        for i in np.flatnonzero(lon & lat).tolist():
            # in violation: keep its blame time, or this step starts one
            vid = ids[i]
            onset = self._onsets.get(vid)
            if onset is None:
                prev = self._last.flags(vid)
                if prev is not None and prev[0] != prev[1]:
                    cause = "longitudinal" if prev[1] else "lateral"  # what was safe before
                    onset = Onset(me, states.other(i), cause)
                else:  # both turned unsafe at once, or it came in sight in danger
                    onset = Onset(me, states.other(i), "both")
            onsets[vid] = onset
        self._onsets = onsets
        return states
