"""Study metrics of one run (a runner callback): realised and local density, distance, speed,
hard braking, peak deceleration, unplanned lane departures.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from oapp_sumo.sim.callbacks import RunCallback
from oapp_sumo.studies.density.schema import MetricsConfig
from oapp_sumo.studies.density.traffic import (
    EGO_ID,
)


@dataclass
class StudyMetrics(RunCallback):
    """Study metrics of one run, from the ego's first controlled step on.

    Realised density: human vehicles in the simulation (all of them are on the used road,
    they leave at its end) per km and lane, sampled every ``density_sample_s`` of the measured
    period; local density: vehicles around the ego within ``local_window_m`` along the road.
    """

    cfg: MetricsConfig
    step_s: float
    road_length_m: float
    lane_count: int
    steps: int = 0
    speed_sum_mps: float = 0.0
    s_first_m: float | None = None
    s_last_m: float = 0.0
    ego_depart_s: float | None = None
    hard_braking_events: int = 0
    #: [m/s^2] the largest deceleration of the ego from one step to the next, from
    #: ``cfg.decel_settle_s`` after its entry on (0: it never braked then)
    max_decel_mps2: float = 0.0
    unplanned_lane_departures: int = 0
    density_samples: list[float] = field(default_factory=list)
    local_samples: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._run: Any = None
        self._v_prev: float | None = None
        self._lane_prev: int | None = None
        self._braking = False
        self._next_sample_s = -math.inf

    def on_start(self, run: Any) -> None:
        self._run = run

    def on_end(self, summary: dict[str, Any]) -> None:
        self._run = None

    def on_step(self, r: Any) -> None:
        v = float(r.ego.vx_mps)
        self.steps += 1
        self.speed_sum_mps += v
        if self.s_first_m is None:
            self.s_first_m = float(r.s_m)
            self.ego_depart_s = float(r.time_s)
        self.s_last_m = float(r.s_m)
        if self._v_prev is not None:
            decel = (self._v_prev - v) / self.step_s
            if r.time_s - (self.ego_depart_s or 0.0) >= self.cfg.decel_settle_s - 1e-9:
                self.max_decel_mps2 = max(self.max_decel_mps2, decel)
            hard = decel >= self.cfg.hard_braking_mps2
            if hard and not self._braking:
                self.hard_braking_events += 1
            self._braking = hard
        self._v_prev = v
        if self._lane_prev is not None and r.lane_index != self._lane_prev:
            self.unplanned_lane_departures += 1
        self._lane_prev = r.lane_index
        if r.time_s >= self._next_sample_s - 1e-9 and self._run is not None:
            self._next_sample_s = r.time_s + self.cfg.density_sample_s
            self._sample(r)

    def _sample(self, r: Any) -> None:
        run = self._run
        ids = run.sumo.vehicle_ids()
        humans = len(ids) - (EGO_ID in ids)
        lane_km = self.road_length_m / 1000.0 * self.lane_count
        self.density_samples.append(humans / lane_km)
        lo = max(0.0, r.s_m - self.cfg.local_window_m)
        hi = min(self.road_length_m, r.s_m + self.cfg.local_window_m)
        if hi > lo:
            n = 0
            if len(r.around):
                s = r.around_s_m
                n = int(np.count_nonzero((s >= lo) & (s <= hi)))
            self.local_samples.append(n / ((hi - lo) / 1000.0 * self.lane_count))

    def values(self) -> dict[str, Any]:
        distance_km = (self.s_last_m - (self.s_first_m or 0.0)) / 1000.0 if self.steps else 0.0
        return {
            "density_realised_veh_per_km_lane": _mean_or_none(self.density_samples),
            "density_local_veh_per_km_lane": _mean_or_none(self.local_samples),
            "ego_depart_s": self.ego_depart_s,
            "measured_s": round(self.steps * self.step_s, 9),
            "distance_km": distance_km,
            "mean_speed_mps": self.speed_sum_mps / self.steps if self.steps else None,
            "hard_braking_events": self.hard_braking_events,
            "max_decel_mps2": self.max_decel_mps2,
            "unplanned_lane_departures": self.unplanned_lane_departures,
        }


def _mean_or_none(values: Sequence[float]) -> float | None:
    return float(np.mean(values)) if values else None
