"""Traffic-density studies: densities × planners × seeds, run in parallel, resumable.

A study file (YAML, ``docs/study-format.md``) names a road, the traffic densities, the
planners, the number of seeds per cell, the traffic mix, the forced two-lane changes, the
sensor, warm-up and measured duration and what to keep per run. :func:`load_study` validates
it strictly (:func:`~oapp_sumo.config.loader.build_dataclass`, one-line :class:`UserError`).

Runs. Every (density, planner, seed index) is one run with a key ``run_id``. Its random
streams are derived from the key with SHA-256 (:func:`derive_seed`): the traffic (route file),
SUMO's ``--seed`` and the forced lane changes, each from (study seed, density, seed index),
so the three planners of a cell meet the same traffic (common random numbers) and a run
gives the same result wherever and whenever it runs. Each run is a fresh Python process
(:func:`run_in_subprocess`; libsumo runs one simulation per process, and a SUMO crash then
costs only that run). Locally ``--workers N`` such processes run at once; with Dask each
task starts one on its worker.

Study folder::

    study.yaml               the resolved study (what was run; --resume checks it)
    results/<run_id>.json    one row per finished run, written atomically the moment it ends
    results.csv              all rows in study order (and results.parquet with pyarrow),
                             rewritten atomically after a finished run (at most every
                             CONSOLIDATE_EVERY_S) and at the end
    runs/<run_id>/           summary.json, config.yaml, traffic.rou.xml, lane_changes.json,
                             on request trace.csv, ssm.xml, fcd.xml.gz / fcd.parquet
    aggregate.csv, summary.md, plots/*.png   (oapp_sumo.studies.density.aggregate)

``--resume`` skips every run with a row in ``results/`` (``--retry-failed`` re-runs those
with status ``error``). A run that was cut off leaves no row and runs again from scratch, so
an interrupted and resumed study has exactly the rows of an uninterrupted one.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import math
import os
import pickle
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml

from oapp_sumo.config.loader import (
    UserError,
    build_dataclass,
    load_yaml,
    merge_mappings,
    resolve_file,
    to_plain,
)
from oapp_sumo.config.scenario import SensorConfig
from oapp_sumo.sim.callbacks import RunCallback
from oapp_sumo.sim.sumo_files import read_road, read_vtype
from oapp_sumo.studies.density.traffic import (
    EGO_ID,
    EGO_VTYPES,
    TRAFFIC_VTYPES,
    EgoEntry,
    ForcedLaneChanges,
    LaneChangeConfig,
    TrafficConfig,
    plan_traffic,
    write_routes,
)

DASK_CONNECT_TIMEOUT = "10s"
"""How long to try to reach the Dask scheduler."""
CONSOLIDATE_EVERY_S = 2.0
"""[s] shortest time between two rebuilds of results.csv / results.parquet during a study."""
MAX_DENSITY_VEH_PER_KM_LANE = 150.0
"""[veh/km/lane] upper bound of a target density (about the jam density of cars)."""
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


# -- the study file ---------------------------------------------------------------------------
@dataclass(frozen=True)
class RoadConfig:
    """The road (section ``road``).

    Attributes:
        network: SUMO ``.net.xml`` (relative to the study file).
        edges: the route's edges; empty: the network's one chain of edges.
        length_m: used length from the route's start [m]; null: the whole route.
    """

    network: str
    edges: tuple[str, ...] = ()
    length_m: float | None = None

    def __post_init__(self) -> None:
        if self.length_m is not None and not self.length_m > 0:
            raise ValueError(f"RoadConfig.length_m must be > 0, got {self.length_m!r}")


@dataclass(frozen=True)
class EgoStudyConfig:
    """Where the ego enters (section ``ego``).

    The ego takes the place of a human "slot" car at the end of the warm-up; the slot car
    starts with the initial traffic and keeps its lane.

    Attributes:
        start_pos_m: the slot car's front-bumper position along the route at t = 0 [m], on
            the route's first edge.
        lane: the slot car's lane (0 rightmost); null: a random lane per seed.
        vtype: the ego's vType id in ``routes/vtypes.add.xml``.
    """

    start_pos_m: float = 100.0
    lane: int | None = None
    vtype: str = "ego"

    def __post_init__(self) -> None:
        if not self.start_pos_m >= 5.0:
            raise ValueError(f"EgoStudyConfig.start_pos_m must be >= 5, got {self.start_pos_m!r}")
        if self.lane is not None and self.lane < 0:
            raise ValueError(f"EgoStudyConfig.lane must be >= 0, got {self.lane!r}")


@dataclass(frozen=True)
class MetricsConfig:
    """Thresholds of the study metrics (section ``metrics``).

    Attributes:
        hard_braking_mps2: a hard-braking event starts when the ego decelerates by at least
            this much [m/s^2], > 0.
        density_sample_s: interval of the realised-density samples [s], > 0.
        local_window_m: half length of the window around the ego of the local density [m].
    """

    hard_braking_mps2: float = 4.0
    density_sample_s: float = 1.0
    local_window_m: float = 200.0

    def __post_init__(self) -> None:
        for name in ("hard_braking_mps2", "density_sample_s", "local_window_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"MetricsConfig.{name} must be > 0, got {value!r}")


@dataclass(frozen=True)
class OutputsConfig:
    """What each run keeps besides summary.json, config.yaml and lane_changes.json.

    Attributes:
        fcd: SUMO's FCD output of every vehicle, compressed: "none", "xml.gz" or "parquet".
        trace: keep the ego's per-step ``trace.csv``.
        ssm: keep SUMO's SSM output ``ssm.xml``.
        routes: keep the generated route files.
    """

    fcd: Literal["none", "xml.gz", "parquet"] = "none"
    trace: bool = False
    ssm: bool = False
    routes: bool = True


@dataclass(frozen=True)
class Study:
    """A validated study. Paths are absolute once loaded (:func:`load_study`)."""

    name: str
    road: RoadConfig
    densities_veh_per_km_lane: tuple[float, ...]
    planners: tuple[str, ...] = ("pf-cs", "pf-sp", "pf-oapp")
    seeds: int = 10
    seed: int = 0
    warmup_s: float = 10.0
    duration_s: float = 40.0
    step_length_s: float = 0.05
    lateral_resolution_m: float = 0.25
    traffic: TrafficConfig = field(default_factory=TrafficConfig)
    lane_changes: LaneChangeConfig = field(default_factory=LaneChangeConfig)
    ego: EgoStudyConfig = field(default_factory=EgoStudyConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    metrics: MetricsConfig = field(default_factory=MetricsConfig)
    outputs: OutputsConfig = field(default_factory=OutputsConfig)
    run_timeout_s: float | None = None

    def __post_init__(self) -> None:
        if not _NAME_RE.match(self.name):
            raise ValueError(
                f"Study.name must be letters, digits, '.', '_' or '-', got {self.name!r}"
            )
        if not self.densities_veh_per_km_lane:
            raise ValueError("Study.densities_veh_per_km_lane must list at least one density")
        for k in self.densities_veh_per_km_lane:
            if not 0 < k <= MAX_DENSITY_VEH_PER_KM_LANE:
                raise ValueError(
                    "Study.densities_veh_per_km_lane: every density must be in "
                    f"(0, {MAX_DENSITY_VEH_PER_KM_LANE:g}] veh/km/lane, got {k!r}"
                )
        labels = [format(k, "g") for k in self.densities_veh_per_km_lane]
        if len(set(labels)) != len(labels):
            raise ValueError("Study.densities_veh_per_km_lane must not repeat a density")
        if not self.planners:
            raise ValueError("Study.planners must list at least one planner")
        names = [planner_label(p) for p in self.planners]
        if len(set(names)) != len(names):
            raise ValueError(f"Study.planners must not repeat a planner, got {list(names)!r}")
        if not 1 <= self.seeds <= 100_000:
            raise ValueError(f"Study.seeds must be in [1, 100000], got {self.seeds!r}")
        if self.seed < 0:
            raise ValueError(f"Study.seed must be >= 0, got {self.seed!r}")
        if not self.warmup_s >= 0:
            raise ValueError(f"Study.warmup_s must be >= 0, got {self.warmup_s!r}")
        if not self.duration_s > 0:
            raise ValueError(f"Study.duration_s must be > 0, got {self.duration_s!r}")
        if not 0 < self.step_length_s <= 1:
            raise ValueError(f"Study.step_length_s must be in (0, 1], got {self.step_length_s!r}")
        if not self.lateral_resolution_m > 0:
            raise ValueError(
                f"Study.lateral_resolution_m must be > 0, got {self.lateral_resolution_m!r}"
            )
        if self.run_timeout_s is not None and not self.run_timeout_s > 0:
            raise ValueError(f"Study.run_timeout_s must be > 0, got {self.run_timeout_s!r}")

    @property
    def end_s(self) -> float:
        """Simulated time of a run: warm-up plus measured duration [s]."""
        return self.warmup_s + self.duration_s


def planner_label(spec: str) -> str:
    """Short name of a ``--planner`` spec for run ids and results."""
    if ":" in spec and not spec.endswith((".yaml", ".yml")):
        return spec.rpartition(":")[2]
    if spec.endswith((".yaml", ".yml")):
        return Path(spec).stem
    return spec


def load_study(path: Path, quick: bool = False) -> Study:
    """Load and validate a study file; ``quick`` applies its ``quick`` section on top."""
    path = Path(path)
    src = str(path)
    data = load_yaml(path)
    quick_data = data.pop("quick", None)
    if quick_data is not None and not isinstance(quick_data, Mapping):
        raise UserError(f"{src}: key 'quick': expected a mapping of study keys")
    if quick:
        if quick_data is None:
            raise UserError(f"{src}: --quick: the study file has no 'quick' section")
        if "quick" in quick_data:
            raise UserError(f"{src}: key 'quick.quick': not allowed")
        name = quick_data.get("name", f"{data.get('name', 'study')}-quick")
        data = merge_mappings(data, quick_data)
        data["name"] = name
    study = build_dataclass(Study, data, src)
    base = path.parent
    road = replace(
        study.road, network=resolve_file(base, study.road.network, "road.network", src, "study")
    )
    vtypes = (
        resolve_file(base, study.traffic.vtypes, "traffic.vtypes", src, "study")
        if study.traffic.vtypes
        else str(TRAFFIC_VTYPES)
    )
    planners = []
    for i, spec in enumerate(study.planners):
        planners.append(_check_planner(spec, base, f"planners[{i}]", src))
    study = replace(
        study,
        road=road,
        traffic=replace(study.traffic, vtypes=vtypes),
        planners=tuple(planners),
    )
    _check_against_network(study, src)
    return study


def _check_planner(spec: str, base: Path, key: str, source: str) -> str:
    """Resolve a planner spec once (so that a bad one fails now); returns it, paths absolute."""
    from oapp_sumo.config.parameter_sets import BUILTIN, resolve_planner

    if spec.endswith((".yaml", ".yml")):
        p = Path(spec)
        p = p if p.is_absolute() else (base / p).resolve()
        if not p.is_file():
            raise UserError(
                f"{source}: key '{key}': planner file {spec!r} not found (relative to the "
                "study file)"
            )
        spec = str(p)
    elif spec not in BUILTIN and ":" not in spec:
        raise UserError(
            f"{source}: key '{key}': value {spec!r} is not allowed; expected one of "
            f"{', '.join(BUILTIN)}, a path to a .yaml parameter set, or module:Class"
        )
    try:
        resolve_planner(spec)
    except UserError as exc:
        raise UserError(f"{source}: key '{key}': {exc}") from None
    return spec


def _check_against_network(study: Study, src: str) -> None:
    road = read_road(Path(study.road.network), study.road.edges, study.road.length_m, src)
    n = road.lane_count
    if study.ego.lane is not None and study.ego.lane >= n:
        raise UserError(
            f"{src}: key 'ego.lane': value {study.ego.lane} is not allowed; the road has "
            f"lanes 0..{n - 1}"
        )
    bad = [lane for lane in study.traffic.truck_lanes if lane >= n]
    if bad and study.traffic.truck_share > 0:
        raise UserError(
            f"{src}: key 'traffic.truck_lanes': lane {bad[0]} is not allowed; the road has "
            f"lanes 0..{n - 1}"
        )
    if study.lane_changes.rate_per_veh_h > 0 and n < 3:
        raise UserError(
            f"{src}: key 'lane_changes.rate_per_veh_h': two-lane changes need at least 3 "
            f"lanes, the road has {n}; set the rate to 0"
        )
    if study.ego.start_pos_m > min(road.edge_lengths_m[0], road.length_m):
        raise UserError(
            f"{src}: key 'ego.start_pos_m': value {study.ego.start_pos_m:g} is not allowed; "
            f"expected at most {min(road.edge_lengths_m[0], road.length_m):g} m (on the "
            "route's first edge, within the road)"
        )
    reach = study.ego.start_pos_m + study.end_s * road.speed_limit_mps
    if reach > road.length_m + 1e-6:
        raise UserError(
            f"{src}: key 'road.length_m': value {road.length_m:g} is not allowed; at the speed "
            f"limit the ego (from {study.ego.start_pos_m:g} m, through warmup_s and duration_s) "
            f"reaches {reach:g} m, past the end of the traffic (shorten the run or lengthen "
            "the road)"
        )
    tv = Path(study.traffic.vtypes or TRAFFIC_VTYPES)
    read_vtype(tv, study.traffic.car_type, "traffic.car_type", src)
    if study.traffic.truck_share > 0:
        read_vtype(tv, study.traffic.truck_type, "traffic.truck_type", src)
    read_vtype(EGO_VTYPES, study.ego.vtype, "ego.vtype", src)


# -- runs -------------------------------------------------------------------------------------
def derive_seed(study_seed: int, stream: str, density: float, seed_index: int) -> int:
    """A 31-bit seed from the run key (SHA-256, stable across processes and machines)."""
    text = f"oapp-sumo|{study_seed}|{stream}|{density:.9g}|{seed_index}"
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "big") & 0x7FFF_FFFF


@dataclass(frozen=True)
class RunSpec:
    """One run of a study (picklable): the study, the key and where to put the outputs."""

    study: Study
    density_veh_per_km_lane: float
    planner: str
    seed_index: int
    out_dir: Path
    network: Path
    vtype_files: tuple[Path, ...]

    @property
    def run_id(self) -> str:
        return run_id(self.density_veh_per_km_lane, self.planner, self.seed_index)

    def seed_of(self, stream: str) -> int:
        return derive_seed(self.study.seed, stream, self.density_veh_per_km_lane, self.seed_index)


def run_id(density: float, planner: str, seed_index: int) -> str:
    return f"k{density:g}-{planner_label(planner)}-s{seed_index:03d}"


def expand_runs(study: Study, out_dir: Path) -> list[RunSpec]:
    """Every run of the study, in the canonical order (density, planner, seed index)."""
    vtypes = [EGO_VTYPES, Path(study.traffic.vtypes or TRAFFIC_VTYPES)]
    files = tuple(dict.fromkeys(p.resolve() for p in vtypes))
    return [
        RunSpec(
            study=study,
            density_veh_per_km_lane=k,
            planner=planner,
            seed_index=i,
            out_dir=out_dir / "runs" / run_id(k, planner, i),
            network=Path(study.road.network),
            vtype_files=files,
        )
        for k in study.densities_veh_per_km_lane
        for planner in study.planners
        for i in range(study.seeds)
    ]


# -- the result row ---------------------------------------------------------------------------
KEY_COLUMNS = (
    "run_id",
    "study",
    "density_veh_per_km_lane",
    "planner",
    "seed_index",
    "traffic_seed",
    "sumo_seed",
    "lane_change_seed",
    "status",
    "error",
)
STUDY_COLUMNS = (
    "density_realised_veh_per_km_lane",
    "density_local_veh_per_km_lane",
    "vehicles_initial",
    "vehicles_inflow",
    "trucks",
    "ego_lane",
    "ego_depart_s",
    "measured_s",
    "distance_km",
    "mean_speed_mps",
    "hard_braking_events",
    "unplanned_lane_departures",
    "emergence_events",
    "emergence_per_veh_km",
    "forced_lane_changes",
    "cut_ins",
    "cut_ins_unavailable",
)
SUMMARY_COLUMNS = (
    "collisions",
    "max_lateral_deviation_m",
    "max_abs_yaw_deg",
    "max_abs_sideslip_deg",
    "max_abs_steer_deg",
    "steer_saturated_s",
    "min_speed_mps",
    "min_ttc_s",
    "local_minimum",
    "local_minimum_first_s",
    "rss_violation_s",
    "steps",
    "sim_time_s",
    "end_reason",
    "sumo_version",
    "emergence_times_s",
    "emergence_vehicles",
    "collision_events",
    "events_fired",
    "wall_time_s",
)
TIMING_COLUMNS = ("run_wall_time_s",)
COLUMNS = KEY_COLUMNS + STUDY_COLUMNS + SUMMARY_COLUMNS + TIMING_COLUMNS
WALL_TIME_COLUMNS = ("wall_time_s", "run_wall_time_s")
"""Columns that differ between otherwise identical runs."""
_SUMMARY_KEYS_IN_KEY = ("planner", "scenario", "seed")
JSON_COLUMNS = ("emergence_times_s", "emergence_vehicles", "collision_events", "events_fired")
INT_COLUMNS = frozenset(
    {
        "seed_index",
        "traffic_seed",
        "sumo_seed",
        "lane_change_seed",
        "vehicles_initial",
        "vehicles_inflow",
        "trucks",
        "ego_lane",
        "hard_braking_events",
        "unplanned_lane_departures",
        "emergence_events",
        "forced_lane_changes",
        "cut_ins",
        "cut_ins_unavailable",
        "collisions",
        "steps",
    }
)
BOOL_COLUMNS = frozenset({"local_minimum"})
STR_COLUMNS = frozenset(
    {"run_id", "study", "planner", "status", "error", "end_reason", "sumo_version", *JSON_COLUMNS}
)


def _key_row(spec: RunSpec) -> dict[str, Any]:
    return {
        "run_id": spec.run_id,
        "study": spec.study.name,
        "density_veh_per_km_lane": spec.density_veh_per_km_lane,
        "planner": planner_label(spec.planner),
        "seed_index": spec.seed_index,
        "traffic_seed": spec.seed_of("traffic"),
        "sumo_seed": spec.seed_of("sumo"),
        "lane_change_seed": spec.seed_of("lane-changes"),
        "status": "ok",
        "error": None,
    }


def error_row(spec: RunSpec, message: str) -> dict[str, Any]:
    """The row of a run that failed: its key, status ``error`` and a one-line message."""
    row = _key_row(spec)
    line = " ".join(str(message).split())
    row.update(status="error", error=line[:500] or "unknown error")
    return row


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
            hard = (self._v_prev - v) / self.step_s >= self.cfg.hard_braking_mps2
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
            "unplanned_lane_departures": self.unplanned_lane_departures,
        }


def _mean_or_none(values: Sequence[float]) -> float | None:
    return float(np.mean(values)) if values else None


def execute_run(spec: RunSpec, extra_callbacks: Sequence[RunCallback] = ()) -> dict[str, Any]:
    """Carry out one run in this process (call it in a fresh process) and return its row.

    ``extra_callbacks`` are added to the run's own (e.g. a timer of a benchmark).
    """
    from oapp_sumo.config.parameter_sets import resolve_planner
    from oapp_sumo.config.scenario import EgoConfig, Scenario
    from oapp_sumo.sim.runner import Simulation

    study = spec.study
    out = spec.out_dir
    row = _key_row(spec)
    try:
        if out.exists():
            shutil.rmtree(out)
        out.mkdir(parents=True)
        road = read_road(spec.network, study.road.edges, study.road.length_m)
        tv = spec.vtype_files[-1]
        car = read_vtype(tv, study.traffic.car_type, "traffic.car_type")
        truck = (
            read_vtype(tv, study.traffic.truck_type, "traffic.truck_type")
            if study.traffic.truck_share > 0
            else car
        )
        ego = read_vtype(spec.vtype_files[0], study.ego.vtype, "ego.vtype")
        plan = plan_traffic(
            road,
            spec.density_veh_per_km_lane,
            study.traffic,
            car,
            truck,
            ego,
            ego_lane=study.ego.lane,
            ego_start_pos_m=study.ego.start_pos_m,
            end_s=study.end_s,
            rng=np.random.default_rng(spec.seed_of("traffic")),
        )
        routes = write_routes(
            plan,
            road,
            out,
            comment=f"oapp-sumo study {study.name}, run {spec.run_id}, "
            f"traffic seed {spec.seed_of('traffic')}",
        )
        scenario = Scenario(
            name=study.name,
            network=str(spec.network),
            routes=(str(routes),),
            additional=tuple(str(p) for p in spec.vtype_files),
            step_length_s=study.step_length_s,
            duration_s=study.end_s,
            seed=spec.seed_of("sumo"),
            ego=EgoConfig(id=EGO_ID, planner=spec.planner),
            sensor=study.sensor,
            lateral_resolution_m=study.lateral_resolution_m,
        )
        metrics = StudyMetrics(study.metrics, study.step_length_s, road.length_m, road.lane_count)
        changes = ForcedLaneChanges(
            study.lane_changes, spec.seed_of("lane-changes"), study.step_length_s
        )
        fcd = None if study.outputs.fcd == "none" else out / f"fcd.{study.outputs.fcd}"
        summary = Simulation(
            scenario,
            resolve_planner(spec.planner),
            out,
            fcd_path=fcd,
            callbacks=[metrics, *extra_callbacks],
            actors=[EgoEntry(study.warmup_s, study.ego.vtype), changes],
            progress=False,
        ).run()
    except Exception as exc:
        return error_row(spec, f"{type(exc).__name__}: {exc}")
    (out / "lane_changes.json").write_text(
        json.dumps(
            {"events": changes.events, "cut_ins_unavailable": changes.cut_ins_unavailable},
            indent=1,
        )
        + "\n",
        encoding="utf-8",
    )
    for keep, names in (
        (study.outputs.trace, ["trace.csv"]),
        (study.outputs.ssm, ["ssm.xml"]),
        (study.outputs.routes, [routes.name]),
    ):
        if not keep:
            for name in names:
                (out / name).unlink(missing_ok=True)
    values = metrics.values()
    row.update(values)
    emergences = len(summary.get("emergence_times_s") or [])
    row.update(
        vehicles_initial=plan.initial_count,
        vehicles_inflow=plan.inflow_count,
        trucks=plan.truck_count,
        ego_lane=plan.ego_lane,
        emergence_events=emergences,
        emergence_per_veh_km=emergences / values["distance_km"]
        if values["distance_km"] > 0
        else None,
        forced_lane_changes=len(changes.events),
        cut_ins=sum(e["kind"] == "cut_in" for e in changes.events),
        cut_ins_unavailable=changes.cut_ins_unavailable,
    )
    for key, value in summary.items():
        if key in _SUMMARY_KEYS_IN_KEY:
            continue
        row[key] = json.dumps(value) if isinstance(value, list | dict) else value
    return row


# -- one run in a fresh process ---------------------------------------------------------------
_CHILD_CODE = "from oapp_sumo.studies.density.study import child_main; child_main()"
_PARENT_POLL_S = 0.2


def _exit_with_parent() -> None:
    """End this process soon after its parent died (SIGKILL leaves no other trace)."""
    parent = os.getppid()

    def watch() -> None:
        while True:
            time.sleep(_PARENT_POLL_S)
            if os.getppid() != parent:
                os._exit(3)

    threading.Thread(target=watch, daemon=True, name="parent-watch").start()


def child_main() -> None:
    """Entry point of a run process: a pickled :class:`RunSpec` on stdin, row file in argv."""
    _exit_with_parent()
    result = Path(sys.argv[1])
    spec = pickle.loads(sys.stdin.buffer.read())
    row = execute_run(spec)
    atomic_write_bytes(result, json.dumps(row).encode())


_RUNNING: set[subprocess.Popen[bytes]] = set()
_RUNNING_LOCK = threading.Lock()


def run_in_subprocess(spec: RunSpec) -> dict[str, Any]:
    """Run ``spec`` in a fresh Python process and return its row (an error row if it failed)."""
    t0 = time.perf_counter()
    spec.out_dir.parent.mkdir(parents=True, exist_ok=True)
    result = spec.out_dir.parent / f".{spec.run_id}.row.json"
    result.unlink(missing_ok=True)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    with subprocess.Popen(
        [sys.executable, "-c", _CHILD_CODE, str(result)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    ) as proc:
        with _RUNNING_LOCK:
            _RUNNING.add(proc)
        try:
            _, err = proc.communicate(pickle.dumps(spec), timeout=spec.study.run_timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            err = None
        finally:
            with _RUNNING_LOCK:
                _RUNNING.discard(proc)
    if err is None:
        row = error_row(spec, f"timeout: the run took longer than {spec.study.run_timeout_s} s")
    elif proc.returncode == 0 and result.is_file():
        row = json.loads(result.read_text(encoding="utf-8"))
    else:
        lines = [ln for ln in err.decode(errors="replace").splitlines() if ln.strip()]
        tail = lines[-1] if lines else ""
        row = error_row(spec, f"run process exited with status {proc.returncode}: {tail}")
    result.unlink(missing_ok=True)
    row["run_wall_time_s"] = round(time.perf_counter() - t0, 3)
    return row


def _stop_running() -> None:
    """Kill the run processes of this process (the study was interrupted)."""
    with _RUNNING_LOCK:
        running = list(_RUNNING)
    for proc in running:
        with contextlib.suppress(OSError):
            proc.kill()


def dask_task(spec: RunSpec, inputs: dict[str, bytes]) -> tuple[dict[str, Any], dict[str, bytes]]:
    """A run on a Dask worker: inputs and outputs travel as bytes (no shared file system).

    ``inputs`` holds the network and vType files by name; the run goes to a temporary folder
    and its kept files come back for the client to write into the study folder.
    """
    with tempfile.TemporaryDirectory(prefix="oapp-sumo-run-") as tmp:
        root = Path(tmp)
        names = {}
        for name, data in inputs.items():
            p = root / "inputs" / name
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)
            names[name] = p
        local = replace(
            spec,
            out_dir=root / "runs" / spec.run_id,
            network=names[spec.network.name],
            vtype_files=tuple(names[p.name] for p in spec.vtype_files),
        )
        row = run_in_subprocess(local)
        files = {}
        if local.out_dir.is_dir():
            for p in sorted(local.out_dir.rglob("*")):
                if p.is_file():
                    files[p.relative_to(local.out_dir).as_posix()] = p.read_bytes()
    return row, files


# -- the results store ------------------------------------------------------------------------
def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``path`` so that it is either the old or the new file, never a partial one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _csv_cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def parse_cell(column: str, text: str) -> Any:
    """A CSV cell back to its value (None for an empty cell)."""
    if text == "":
        return None
    if column in STR_COLUMNS:
        return text
    if column in BOOL_COLUMNS:
        return text == "true"
    if column in INT_COLUMNS:
        return int(text)
    try:
        return float(text)
    except ValueError:
        return text


def ordered_columns(rows: Iterable[Mapping[str, Any]]) -> list[str]:
    """The documented columns, then any other key (sorted) that the rows carry."""
    extra = sorted({k for r in rows for k in r} - set(COLUMNS))
    return [*COLUMNS, *extra]


class ResultStore:
    """The study folder: one JSON row per run, consolidated CSV/Parquet, run folders."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self.rows_dir = self.root / "results"
        self.runs_dir = self.root / "runs"
        self._last_consolidated = -math.inf
        self._cache: dict[str, dict[str, Any]] | None = None

    def clean_partial(self) -> None:
        """Remove temporary files a killed study left behind."""
        for folder in (self.rows_dir, self.runs_dir):
            if folder.is_dir():
                for p in folder.glob(".*.tmp"):
                    p.unlink(missing_ok=True)
                for p in folder.glob(".*.row.json"):
                    p.unlink(missing_ok=True)

    def rows(self) -> dict[str, dict[str, Any]]:
        """Every stored row by run id (read from ``results/`` once, then kept up to date)."""
        if self._cache is None:
            self._cache = self._read_rows()
        return dict(self._cache)

    def _read_rows(self) -> dict[str, dict[str, Any]]:
        out = {}
        if self.rows_dir.is_dir():
            for p in sorted(self.rows_dir.glob("*.json")):
                if p.name.startswith("."):
                    continue
                row = json.loads(p.read_text(encoding="utf-8"))
                out[row["run_id"]] = row
        return out

    def write_row(self, row: Mapping[str, Any]) -> None:
        data = json.dumps(dict(row), indent=1, allow_nan=False, default=_json_default)
        atomic_write_bytes(self.rows_dir / f"{row['run_id']}.json", (data + "\n").encode())
        if self._cache is not None:
            self._cache[row["run_id"]] = json.loads(data)

    def write_run_files(self, rid: str, files: Mapping[str, bytes]) -> None:
        folder = self.runs_dir / rid
        if folder.exists():
            shutil.rmtree(folder)
        for name, data in files.items():
            p = folder / name
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)

    def consolidate(self, order: Sequence[str] | None = None, force: bool = True) -> list[dict]:
        """Rebuild results.csv (and results.parquet) from the rows, in ``order`` of run ids."""
        now = time.monotonic()
        if not force and now - self._last_consolidated < CONSOLIDATE_EVERY_S:
            return []
        self._last_consolidated = now
        by_id = self.rows()
        ids = [r for r in order if r in by_id] if order else sorted(by_id, key=_row_sort_key)
        ids += sorted(set(by_id) - set(ids))
        rows = [by_id[r] for r in ids]
        write_table(self.root, rows)
        return rows


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _row_sort_key(rid: str) -> tuple[float, str, int]:
    m = re.match(r"^k([^-]+)-(.*)-s(\d+)$", rid)
    if not m:
        return (math.inf, rid, 0)
    return (float(m.group(1)), m.group(2), int(m.group(3)))


def _clean_float(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_table(root: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write ``results.csv`` and, with pyarrow, ``results.parquet`` atomically."""
    columns = ordered_columns(rows)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for r in rows:
        writer.writerow([_csv_cell(r.get(c)) for c in columns])
    atomic_write_bytes(root / "results.csv", buf.getvalue().encode())
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return
    arrays = {}
    for c in columns:
        values = [_clean_float(r.get(c)) for r in rows]
        if c in STR_COLUMNS:
            typ = pa.string()
        elif c in BOOL_COLUMNS:
            typ = pa.bool_()
        elif c in INT_COLUMNS:
            typ = pa.int64()
        elif all(v is None or isinstance(v, int | float) for v in values):
            typ = pa.float64()
            values = [None if v is None else float(v) for v in values]
        else:
            typ = pa.string()
            values = [None if v is None else str(v) for v in values]
        arrays[c] = pa.array(values, type=typ)
    sink = pa.BufferOutputStream()
    pq.write_table(pa.table(arrays), sink)
    atomic_write_bytes(root / "results.parquet", sink.getvalue().to_pybytes())


def read_table(path: Path) -> list[dict[str, Any]]:
    """Rows of a ``results.csv`` (typed as documented)."""
    with path.open(newline="", encoding="utf-8") as f:
        return [{k: parse_cell(k, v) for k, v in r.items()} for r in csv.DictReader(f)]


# -- execution --------------------------------------------------------------------------------
def default_workers() -> int:
    """Cores available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


@dataclass
class StudyOutcome:
    """What :func:`run_study` did."""

    out_dir: Path
    total: int
    skipped: int
    ok: int
    failed: int
    wall_s: float
    rows: list[dict[str, Any]]


def _study_record(study: Study) -> dict[str, Any]:
    return to_plain(study)


def _first_difference(a: Any, b: Any, prefix: str = "") -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            d = _first_difference(a.get(k), b.get(k), f"{prefix}{k}.")
            if d:
                return d
        return None
    return None if a == b else prefix.rstrip(".") or "(top level)"


def prepare_folder(study: Study, out_dir: Path, resume: bool) -> ResultStore:
    """Create or reopen the study folder; refuse to mix two studies in one folder."""
    store = ResultStore(out_dir)
    record = _study_record(study)
    meta = out_dir / "study.yaml"
    has_rows = store.rows_dir.is_dir() and any(store.rows_dir.glob("*.json"))
    if resume:
        if meta.is_file():
            old = yaml.safe_load(meta.read_text(encoding="utf-8"))
            diff = _first_difference(old, record)
            if diff:
                raise UserError(
                    f"--resume: {out_dir} holds a different study (key '{diff}' differs); "
                    "use another --out"
                )
        elif has_rows:
            raise UserError(f"--resume: {out_dir} has results but no study.yaml")
    elif has_rows or meta.is_file():
        raise UserError(
            f"--out: {out_dir} already holds a study; add --resume to continue it, or choose "
            "another --out"
        )
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(meta, yaml.safe_dump(record, sort_keys=False).encode())
    store.clean_partial()
    return store


def run_study(
    study: Study,
    out_dir: Path,
    *,
    workers: int | None = None,
    executor: Literal["local", "dask"] = "local",
    scheduler: str | None = None,
    resume: bool = False,
    retry_failed: bool = False,
    progress: bool = True,
) -> StudyOutcome:
    """Run every run of ``study`` not yet in ``out_dir`` and write the results as they come."""
    t0 = time.perf_counter()
    client = _dask_client(scheduler) if executor == "dask" else None
    try:
        store = prepare_folder(study, out_dir, resume)
        runs = expand_runs(study, out_dir)
        order = [r.run_id for r in runs]
        done = store.rows()
        stale = set(done) - set(order)
        if stale:
            raise UserError(
                f"--resume: {out_dir} has rows of runs not in the study: {sorted(stale)[0]}"
            )
        pending = [
            r
            for r in runs
            if r.run_id not in done or (retry_failed and done[r.run_id].get("status") != "ok")
        ]
        counts = {"ok": 0, "failed": 0}
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(
                total=len(runs),
                initial=len(runs) - len(pending),
                unit="run",
                desc=study.name,
                dynamic_ncols=True,
            )

        def finished(row: dict[str, Any], files: Mapping[str, bytes] | None = None) -> None:
            if files is not None:
                store.write_run_files(row["run_id"], files)
            store.write_row(row)
            counts["ok" if row.get("status") == "ok" else "failed"] += 1
            store.consolidate(order, force=False)
            if bar is not None:
                bar.set_postfix(ok=counts["ok"], failed=counts["failed"], refresh=False)
                bar.update(1)

        try:
            if pending and client is not None:
                _run_dask(client, pending, finished)
            elif pending:
                _run_local(pending, workers or default_workers(), finished)
        finally:
            if bar is not None:
                bar.close()
            rows = store.consolidate(order, force=True)
    finally:
        if client is not None:
            client.close()
    return StudyOutcome(
        out_dir=out_dir,
        total=len(runs),
        skipped=len(runs) - len(pending),
        ok=counts["ok"],
        failed=counts["failed"],
        wall_s=time.perf_counter() - t0,
        rows=rows,
    )


def _run_local(
    pending: Sequence[RunSpec], workers: int, finished: Callable[[dict[str, Any]], None]
) -> None:
    """``workers`` run processes at a time; a thread per slot waits for its process."""
    pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="oapp-run")
    futures: dict[Future[dict[str, Any]], RunSpec] = {}
    try:
        for spec in pending:
            futures[pool.submit(run_in_subprocess, spec)] = spec
        remaining = set(futures)
        while remaining:
            done, remaining = wait(remaining, return_when=FIRST_COMPLETED)
            for fut in sorted(done, key=lambda f: futures[f].run_id):
                spec = futures[fut]
                try:
                    row = fut.result()
                except Exception as exc:  # a bug of ours, not of the run: record it
                    row = error_row(spec, f"{type(exc).__name__}: {exc}")
                finished(row)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        _stop_running()
        raise
    pool.shutdown(wait=True)


def _dask_client(scheduler: str | None) -> Any:
    """A client of the Dask scheduler at ``scheduler`` (UserError if it cannot be reached)."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise UserError(
            "--executor dask: dask.distributed is not installed; pip install 'oapp-sumo[dask]'"
        ) from None
    if not scheduler:
        raise UserError("--executor dask needs --scheduler ADDRESS (e.g. tcp://host:8786)")
    try:
        return Client(scheduler, timeout=DASK_CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise UserError(
            f"--scheduler: cannot reach the Dask scheduler at {scheduler!r}: {exc}"
        ) from None


def _run_dask(client: Any, pending: Sequence[RunSpec], finished: Callable[..., None]) -> None:
    """One task per run on the cluster; the network and vType files travel with the tasks."""
    from dask.distributed import as_completed

    names = [pending[0].network, *pending[0].vtype_files]
    if len({p.name for p in names}) != len(names):
        raise UserError("--executor dask: the network and vType files need distinct file names")
    inputs = {p.name: p.read_bytes() for p in names}
    shared = client.scatter(inputs, broadcast=True, hash=False)
    token = uuid.uuid4().hex[:8]
    futures = {}
    for spec in pending:
        key = f"oapp-sumo-{spec.study.name}-{spec.run_id}-{token}"
        futures[key] = (client.submit(dask_task, spec, shared, pure=False, key=key), spec)
    for fut in as_completed([f for f, _ in futures.values()], loop=client.loop):
        spec = futures[fut.key][1]
        try:
            row, files = fut.result()
        except Exception as exc:  # the worker died, or the task could not run
            finished(error_row(spec, f"dask: {type(exc).__name__}: {exc}"))
            continue
        finished(row, files)
