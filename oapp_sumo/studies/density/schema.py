"""The study file (YAML, ``docs/study-format.md``): its dataclasses and :func:`load_study`.

:func:`load_study` validates a study strictly (:func:`~oapp_sumo.config.loader.build_dataclass`,
one-line :class:`UserError`), resolves its paths and checks it against the road network.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal

from oapp_sumo.config.loader import (
    UserError,
    build_dataclass,
    load_yaml,
    merge_mappings,
    resolve_file,
)
from oapp_sumo.config.names import check_name
from oapp_sumo.config.scenario import SensorConfig, check_step_length
from oapp_sumo.sim.sumo_files import read_road, read_vtype
from oapp_sumo.studies.density.traffic import (
    EGO_VTYPES,
    TRAFFIC_VTYPES,
    LaneChangeConfig,
    TrafficConfig,
)

#: SUMO's sublane lane-change model: without the sublane model it runs but misbehaves
#: (SUMO warns "Lane change model did not provide a reason for changing" every step)
SUBLANE_LANE_CHANGE_MODEL = "SL2015"
MAX_DENSITY_VEH_PER_KM_LANE = 150.0
"""[veh/km/lane] upper bound of a target density (about the jam density of cars)."""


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
        decel_settle_s: the peak deceleration ``max_decel_mps2`` is measured from this long
            after the ego's first controlled step [s], >= 0 (at entry the RSS floor brings the
            speed the slot car had down to what the inherited gaps allow, often at the
            vehicle's limit, whatever the planner).
    """

    hard_braking_mps2: float = 4.0
    density_sample_s: float = 1.0
    local_window_m: float = 200.0
    decel_settle_s: float = 3.0

    def __post_init__(self) -> None:
        for name in ("hard_braking_mps2", "density_sample_s", "local_window_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"MetricsConfig.{name} must be > 0, got {value!r}")
        if not (math.isfinite(self.decel_settle_s) and self.decel_settle_s >= 0):
            raise ValueError(
                f"MetricsConfig.decel_settle_s must be >= 0, got {self.decel_settle_s!r}"
            )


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


#: [s] default ``run_timeout_s``: generous (a run takes seconds to minutes), so that a run
#: that hangs cannot stall a study forever
DEFAULT_RUN_TIMEOUT_S = 1800.0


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
    #: [m] SUMO's sublane resolution; None (default): no sublane model (SUMO's default
    #: lane-change model with continuous lane changes, much faster)
    lateral_resolution_m: float | None = None
    traffic: TrafficConfig = field(default_factory=TrafficConfig)
    lane_changes: LaneChangeConfig = field(default_factory=LaneChangeConfig)
    ego: EgoStudyConfig = field(default_factory=EgoStudyConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    metrics: MetricsConfig = field(default_factory=MetricsConfig)
    outputs: OutputsConfig = field(default_factory=OutputsConfig)
    #: [s] wall time of one run before it is stopped as failed; None: no limit
    run_timeout_s: float | None = DEFAULT_RUN_TIMEOUT_S

    def __post_init__(self) -> None:
        check_name("Study.name", self.name)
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
        check_step_length("Study.step_length_s", self.step_length_s)
        if self.lateral_resolution_m is not None and not self.lateral_resolution_m > 0:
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
    types = [(read_vtype(tv, study.traffic.car_type, "traffic.car_type", src), "traffic.car_type")]
    if study.traffic.truck_share > 0:
        truck = read_vtype(tv, study.traffic.truck_type, "traffic.truck_type", src)
        types.append((truck, "traffic.truck_type"))
    types.append((read_vtype(EGO_VTYPES, study.ego.vtype, "ego.vtype", src), "ego.vtype"))
    if study.lateral_resolution_m is None:
        for vt, key in types:
            if dict(vt.attrib).get("laneChangeModel") == SUBLANE_LANE_CHANGE_MODEL:
                raise UserError(
                    f"{src}: key '{key}': vType {vt.id!r} names laneChangeModel "
                    f"{SUBLANE_LANE_CHANGE_MODEL!r}, which needs SUMO's sublane model; set "
                    "lateral_resolution_m (e.g. 0.25) or leave the vType's laneChangeModel out"
                )
