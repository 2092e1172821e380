"""Seeded human traffic at a target density, and forced two-lane changes of human drivers.

Traffic (:func:`plan_traffic`, :func:`write_routes`)
----------------------------------------------------
For a target density ``k`` [veh/km/lane] on the first ``length_m`` of a route through a
SUMO network, one SUMO route file per run holds

- **initial vehicles**, ``round(k * length_km)`` per lane, spread along the road on a grid
  of spacing ``1 / k`` with a random phase per lane and a random jitter per vehicle, all
  departing at ``t = 0`` with the largest safe speed (``departSpeed="max"``);
- an **inflow** at the road's start that holds the density: per lane a Poisson stream of
  rate ``k * v_eq``, with ``v_eq`` the equilibrium speed the generator expects at that
  density (desired speeds, capped by the car-following gap ``(1/k - length - minGap) / tau``);
- the ego's **slot car**: a human car of the ego's size that starts with the initial
  vehicles at the ego's start position and lane (in place of the grid car nearest to it) and
  keeps its lane. At the end of the warm-up :class:`EgoEntry` removes it and puts the ego
  exactly where it was, at its speed: the ego enters with the gaps of a car that was part of
  the traffic (SUMO's own insertion at a fixed place and time either waited tens of seconds
  for a gap in dense traffic or put the ego right behind a leader at a crawl).

Human vehicles leave the road at ``length_m`` (``arrivalPos``); in congested traffic (the
expected speed is limited by the gap) they leave with the expected speed (``arrivalSpeed``),
a downstream bottleneck that keeps the jam from draining from its front. Each vehicle's type
(car or truck; trucks only on ``truck_lanes``) and desired-speed factor come from the run's
own random stream (a :class:`numpy.random.Generator`), so the file is a pure function of the
seed; SUMO's ``--seed`` (derived from the same run key) drives the Krauss dawdling. The
density actually realised is measured during the run, not assumed from these numbers.

Forced two-lane changes (:class:`ForcedLaneChanges`)
----------------------------------------------------
An :class:`~oapp_sumo.sim.callbacks.Actor`, active while the ego is under control. A candidate
is a human vehicle in a zone around the ego (``zone_behind_m`` .. ``zone_ahead_m`` along the
road) that drives steadily centred in its lane, has not been forced before, and has a lane two
to its left or right such that both lanes it enters are free for ``clearance_m`` (bumper to
bumper) around it, the ego included. Together the candidates start abrupt two-lane changes
as a Poisson process of ``rate_per_veh_h`` per candidate and hour (per step an event with
probability ``1 - exp(-rate * candidates * dt)``, then a candidate and one of its free target
lanes uniformly). With probability ``cut_in_share`` an event is a cut-in instead: the mover is
taken among the vehicles the ego cannot see (label ``OCCLUDED``: hidden behind an occluder)
two lanes beside the ego, ``cut_in_min_gap_m`` .. ``cut_in_max_gap_m`` ahead of it, and it
changes into the ego's lane (if there is none, the event is an ordinary change). The lateral
speed is drawn per change. Everything random comes from a generator seeded from the run key.

The change is carried out by SUMO through
:meth:`~oapp_sumo.sim.sumo_adapter.SumoAdapter.start_lane_change` (lane-change mode 0, the
vehicle's ``maxSpeedLat`` set to the drawn lateral speed): continuous in lateral position, at
most the lateral speed times the step length per step. The mover keeps lane-change mode 0
afterwards (it stays in its new lane). Which SUMO model moves it depends on the study's
``lateral_resolution_m`` (:func:`lane_change_options`):

- null (the default): no sublane model. The humans drive SUMO's default lane-change model
  (LC2013) with its continuous lane changes (``--lanechange.duration``): a lane change
  moves the car sideways at its type's ``maxSpeedLat``, occupying both lanes while it
  crosses. The forced change is ``changeLane`` two lanes over at the drawn lateral speed,
  with SUMO's car following and both lanes' followers reacting to it throughout. SUMO's
  step costs a third to a fifth of the sublane model's (docs/performance.md).
- set: SUMO's sublane model (SL2015) at that resolution, as before; the forced change is
  ``changeSublane`` to the target lane's centre with ``lcAccelLat`` raised.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from oapp_sumo.config.resources import ROUTES_DIR
from oapp_sumo.core.checks import in_range
from oapp_sumo.core.perception import Label
from oapp_sumo.sim.callbacks import Actor
from oapp_sumo.sim.runner import Run
from oapp_sumo.sim.step import StepRecord
from oapp_sumo.sim.sumo_files import (
    Road,
    RouteVehicle,
    VehicleType,
    routes_xml,
    vtype_xml,
)

TRAFFIC_VTYPES = ROUTES_DIR / "traffic-vtypes.add.xml"
EGO_VTYPES = ROUTES_DIR / "vtypes.add.xml"
EGO_ID = "ego"
MIN_EQUILIBRIUM_SPEED_MPS = 2.0
"""[m/s] floor of the expected equilibrium speed (keeps the inflow alive in jams)."""
STEADY_OFFSET_M = 0.3
"""[m] a lane-change candidate is at most this far from its lane's centre ..."""
STEADY_LAT_SPEED_MPS = 0.1
"""[m/s] ... and moves sideways slower than this (not in a lane change of its own)."""
LANE_CHANGE_DURATION_S = 3.5
"""[s] SUMO's ``--lanechange.duration`` without the sublane model: switches SUMO's continuous
lane changes on. A type with ``maxSpeedLat`` (both traffic types) changes lanes at that
lateral speed instead (3.5 s per 3.5 m lane at SUMO's default 1 m/s)."""


def lane_change_options(lateral_resolution_m: float | None) -> tuple[str, ...]:
    """SUMO options of a study run's lane changes besides ``--lateral-resolution``.

    With the sublane model (``lateral_resolution_m`` set) none; without it SUMO's
    continuous lane-change model, ``--lanechange.duration`` :data:`LANE_CHANGE_DURATION_S`.
    """
    if lateral_resolution_m is not None:
        return ()
    return ("--lanechange.duration", repr(LANE_CHANGE_DURATION_S))


@dataclass(frozen=True)
class TruncatedNormal:
    """A normal distribution truncated to ``[min, max]`` (rejection sampling).

    Attributes:
        mean: mean of the untruncated normal (unit of the quantity).
        std: standard deviation, >= 0 (0: always ``mean``).
        min, max: bounds, ``min <= mean <= max``.
    """

    mean: float
    std: float = 0.0
    min: float = -math.inf
    max: float = math.inf

    def __post_init__(self) -> None:
        if not self.std >= 0:
            raise ValueError(f"TruncatedNormal.std must be >= 0, got {self.std!r}")
        if not self.min <= self.mean <= self.max:
            raise ValueError(
                f"TruncatedNormal.mean must be in [min, max] = [{self.min}, {self.max}], "
                f"got {self.mean!r}"
            )

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` draws (shape ``(n,)``)."""
        if self.std == 0 or n == 0:
            return np.full(n, self.mean)
        out = rng.normal(self.mean, self.std, n)
        bad = (out < self.min) | (out > self.max)
        while bad.any():
            out[bad] = rng.normal(self.mean, self.std, int(bad.sum()))
            bad = (out < self.min) | (out > self.max)
        return out


@dataclass(frozen=True)
class TrafficConfig:
    """The human traffic of a study (the ``traffic`` section of a study file).

    Attributes:
        truck_share: share of trucks among the human vehicles [-], in [0, 1].
        truck_lanes: lanes trucks drive in (0 rightmost); their share there is raised so that
            the overall share holds (at most 1).
        vtypes: SUMO additional file with the human vehicle types (relative to the study
            file); null: the package's ``routes/traffic-vtypes.add.xml``.
        car_type, truck_type: vType ids in ``vtypes``.
        speed_factor: desired speed / speed limit [-] of each human vehicle.
    """

    truck_share: float = 0.15
    truck_lanes: tuple[int, ...] = (0, 1)
    vtypes: str | None = None
    car_type: str = "traffic_car"
    truck_type: str = "traffic_truck"
    speed_factor: TruncatedNormal = field(
        default_factory=lambda: TruncatedNormal(mean=1.0, std=0.1, min=0.8, max=1.2)
    )

    def __post_init__(self) -> None:
        in_range("TrafficConfig.truck_share", self.truck_share, 0.0, 1.0)
        if self.truck_share > 0 and not self.truck_lanes:
            raise ValueError("TrafficConfig.truck_lanes must name at least one lane")
        if any(lane < 0 for lane in self.truck_lanes) or len(set(self.truck_lanes)) != len(
            self.truck_lanes
        ):
            raise ValueError(
                f"TrafficConfig.truck_lanes must be distinct lane indices >= 0, "
                f"got {list(self.truck_lanes)!r}"
            )
        if not self.speed_factor.min > 0:
            raise ValueError(
                f"TrafficConfig.speed_factor: min must be > 0, got {self.speed_factor.min!r}"
            )


@dataclass(frozen=True)
class LaneChangeConfig:
    """Forced two-lane changes of human drivers (the ``lane_changes`` section).

    Attributes:
        rate_per_veh_h: events per candidate vehicle and hour [1/(veh h)], >= 0.
        cut_in_share: probability that an event is a cut-in from behind an occluder into the
            ego's lane [-], in [0, 1] (if no such vehicle exists it is an ordinary change).
        lateral_speed_mps: lateral speed of the change [m/s], within [0.1, 10].
        zone_ahead_m, zone_behind_m: candidates are at most this far ahead of / behind the
            ego's centre along the road [m].
        cut_in_min_gap_m, cut_in_max_gap_m: bumper-to-bumper gap ahead of the ego within
            which a hidden vehicle may cut in [m].
        clearance_m: free bumper-to-bumper gap needed around the mover in every lane it
            crosses [m].
    """

    rate_per_veh_h: float = 20.0
    cut_in_share: float = 0.5
    lateral_speed_mps: TruncatedNormal = field(
        default_factory=lambda: TruncatedNormal(mean=2.5, std=0.5, min=1.5, max=3.5)
    )
    zone_ahead_m: float = 150.0
    zone_behind_m: float = 50.0
    cut_in_min_gap_m: float = 10.0
    cut_in_max_gap_m: float = 100.0
    clearance_m: float = 3.0

    def __post_init__(self) -> None:
        in_range("LaneChangeConfig.rate_per_veh_h", self.rate_per_veh_h, 0.0, 3600.0)
        in_range("LaneChangeConfig.cut_in_share", self.cut_in_share, 0.0, 1.0)
        ls = self.lateral_speed_mps
        if not (ls.min >= 0.1 and ls.max <= 10.0):
            raise ValueError(
                "LaneChangeConfig.lateral_speed_mps: min and max must be within [0.1, 10], "
                f"got [{ls.min}, {ls.max}]"
            )
        for name in ("zone_ahead_m", "zone_behind_m", "cut_in_min_gap_m", "clearance_m"):
            in_range(f"LaneChangeConfig.{name}", getattr(self, name), 0.0, 10_000.0)
        if not self.cut_in_max_gap_m >= self.cut_in_min_gap_m:
            raise ValueError(
                "LaneChangeConfig.cut_in_max_gap_m must be >= cut_in_min_gap_m, "
                f"got {self.cut_in_max_gap_m!r}"
            )


# -- traffic plan ----------------------------------------------------------------------------
SLOT_ID = "ego.slot"
"""The human car whose place the ego takes at the end of the warm-up (:class:`EgoEntry`)."""
SLOT_TYPE = "ego.slot"
EGO_ROUTE = "ego.route"
_SLOT_LANE_KEEPING = {
    "lcStrategic": "-1",
    "lcCooperative": "-1",
    "lcSpeedGain": "0",
    "lcKeepRight": "0",
    "lcSublane": "0",
    "speedFactor": "1",
    "speedDev": "0",
}


@dataclass(frozen=True)
class TrafficPlan:
    """What :func:`write_routes` writes, plus what the generator expected.

    Attributes:
        vehicles: human vehicles, the ego's slot car among them, in departure order.
        ego_lane: lane of the slot car (and so of the ego when it enters).
        slot_type_xml: the slot car's vType element.
        initial_count, inflow_count, truck_count: human vehicles planned (slot excluded).
        inflow_veh_per_h_lane: inflow rate per lane [veh/h].
        expected_speed_mps: the equilibrium speed per lane the inflow is based on [m/s].
    """

    vehicles: tuple[RouteVehicle, ...]
    ego_lane: int
    slot_type_xml: str
    initial_count: int
    inflow_count: int
    truck_count: int
    inflow_veh_per_h_lane: tuple[float, ...]
    expected_speed_mps: tuple[float, ...]


def _truck_probability(cfg: TrafficConfig, lane_count: int) -> list[float]:
    lanes = [lane for lane in cfg.truck_lanes if lane < lane_count]
    if cfg.truck_share == 0 or not lanes:
        return [0.0] * lane_count
    p = min(1.0, cfg.truck_share * lane_count / len(lanes))
    return [p if lane in lanes else 0.0 for lane in range(lane_count)]


def equilibrium_speed_mps(
    density_veh_per_km_lane: float,
    truck_probability: float,
    car: VehicleType,
    truck: VehicleType,
    speed_limit_mps: float,
    speed_factor_mean: float,
) -> tuple[float, bool]:
    """Expected mean speed [m/s] in a lane at a density, and whether the gap limits it.

    Per type the free speed ``min(maxSpeed, speed factor * limit)``, capped by the speed at
    which Krauss keeps the mean gap: ``(1 / k - mean length - minGap) / tau``; the lane's
    value is the mean over its mix of cars and trucks.
    """
    spacing_m = 1000.0 / density_veh_per_km_lane
    p = truck_probability
    mean_length_m = (1 - p) * car.length_m + p * truck.length_m
    speeds = []
    congested = False
    for vt in (car, truck):
        free = min(vt.max_speed_mps, speed_factor_mean * speed_limit_mps)
        gap_speed = (spacing_m - mean_length_m - vt.min_gap_m) / vt.tau_s
        congested |= vt is car and gap_speed < free
        speeds.append(max(MIN_EQUILIBRIUM_SPEED_MPS, min(free, gap_speed)))
    return (1 - p) * speeds[0] + p * speeds[1], congested


def slot_vtype_xml(car: VehicleType, ego: VehicleType) -> str:
    """The slot car's vType: the human car with the ego's size, keeping its lane."""
    attrib = dict(car.attrib)
    attrib.update(_SLOT_LANE_KEEPING)
    attrib.update(id=SLOT_TYPE, length=repr(ego.length_m), width=repr(ego.width_m))
    attrib["color"] = "1.0,0.6,0.6"
    return vtype_xml(attrib)


def plan_traffic(
    road: Road,
    density_veh_per_km_lane: float,
    cfg: TrafficConfig,
    car: VehicleType,
    truck: VehicleType,
    ego: VehicleType,
    *,
    ego_lane: int | None,
    ego_start_pos_m: float,
    end_s: float,
    rng: np.random.Generator,
) -> TrafficPlan:
    """Seeded initial vehicles, inflow and the ego's slot car (module docstring)."""
    k = density_veh_per_km_lane
    n_lanes = road.lane_count
    p_truck = _truck_probability(cfg, n_lanes)
    slot_lane = int(rng.integers(n_lanes)) if ego_lane is None else ego_lane
    max_len = max(car.length_m, truck.length_m if any(p_truck) else car.length_m)
    max_gap = max(car.min_gap_m, truck.min_gap_m)
    initial: list[tuple[float, int, str, float]] = []
    per_lane = round(k * road.length_m / 1000.0)
    for lane in range(n_lanes):
        if per_lane == 0:
            continue
        spacing = road.length_m / per_lane
        slack = max(0.0, spacing - max_len - max_gap)
        phase = rng.random()
        jitter = rng.uniform(-0.25 * slack, 0.25 * slack, per_lane)
        is_truck = rng.random(per_lane) < p_truck[lane]
        factors = cfg.speed_factor.sample(rng, per_lane)
        lane_cars = []
        for j in range(per_lane):
            vt = truck if is_truck[j] else car
            pos = float((j + phase) * spacing + jitter[j])
            if vt.length_m <= pos <= road.length_m - 0.1:
                lane_cars.append((pos, lane, vt.id, float(factors[j])))
        if lane == slot_lane and lane_cars:
            # The slot car takes the place of the grid car nearest to the ego's start.
            nearest = min(lane_cars, key=lambda v: abs(v[0] - ego_start_pos_m))
            lane_cars.remove(nearest)
        initial += lane_cars
    initial.append((ego_start_pos_m, slot_lane, SLOT_TYPE, 1.0))
    # Front vehicles first: each follower is inserted behind a leader already in place.
    initial.sort(key=lambda v: (-v[0], v[1]))
    expected = [
        equilibrium_speed_mps(
            k, p_truck[lane], car, truck, road.speed_limit_mps, cfg.speed_factor.mean
        )
        for lane in range(n_lanes)
    ]
    speeds = [v for v, _ in expected]
    # In congested traffic the humans leave with the expected speed: a downstream bottleneck
    # that holds the density (a free outflow would drain the jam from its front).
    arrival = [v if congested else None for v, congested in expected]
    rates = [k * v / 1000.0 for v in speeds]  # [veh/s] per lane
    inflow: list[tuple[float, int, str, float]] = []
    for lane in range(n_lanes):
        t = 0.0
        while True:
            t += float(rng.exponential(1.0 / rates[lane]))
            if t >= end_s:
                break
            vt = truck if rng.random() < p_truck[lane] else car
            inflow.append((t, lane, vt.id, float(cfg.speed_factor.sample(rng, 1)[0])))
    inflow.sort(key=lambda v: (v[0], v[1]))
    vehicles: list[RouteVehicle] = []
    i = 0
    for pos, lane, vt_id, factor in initial:
        if vt_id == SLOT_TYPE:
            vehicles.append(RouteVehicle(SLOT_ID, SLOT_TYPE, 0.0, lane, pos, factor))
            continue
        vehicles.append(RouteVehicle(f"init.{i}", vt_id, 0.0, lane, pos, factor, arrival[lane]))
        i += 1
    for j, (t, lane, vt_id, factor) in enumerate(inflow):
        vehicles.append(
            RouteVehicle(f"flow.{j}", vt_id, round(t, 2), lane, None, factor, arrival[lane])
        )
    humans = [v for v in vehicles if v.id != SLOT_ID]
    return TrafficPlan(
        vehicles=tuple(vehicles),
        ego_lane=slot_lane,
        slot_type_xml=slot_vtype_xml(car, ego),
        initial_count=len(initial) - 1,
        inflow_count=len(inflow),
        truck_count=sum(v.vtype == truck.id for v in humans),
        inflow_veh_per_h_lane=tuple(3600.0 * r for r in rates),
        expected_speed_mps=tuple(speeds),
    )


def plan_routes_xml(plan: TrafficPlan, road: Road, comment: str = "") -> str:
    """The plan as a SUMO route file (text): the slot car's type, the routes, the vehicles.

    Human vehicles leave at ``road.length_m`` (``arrivalPos``); the slot car and the ego use
    ``ego.route``, the whole route.
    """
    return routes_xml(
        plan.vehicles,
        road,
        types_xml=(plan.slot_type_xml,),
        whole_route_id=EGO_ROUTE,
        whole_route_vehicles=(SLOT_ID,),
        comment=comment,
    )


def write_routes(plan: TrafficPlan, road: Road, out_dir: Path, comment: str = "") -> Path:
    """Write ``traffic.rou.xml`` into ``out_dir`` and return its path."""
    path = out_dir / "traffic.rou.xml"
    path.write_text(plan_routes_xml(plan, road, comment), encoding="utf-8")
    return path


class EgoEntry(Actor):
    """At the end of the warm-up the ego takes the slot car's place, lane and speed.

    The slot car drove with the traffic since ``t = 0``, so the ego enters with normal gaps
    (SUMO's own insertion at a fixed place kept it out for tens of seconds in dense traffic,
    or put it right behind a leader at a crawl).
    """

    def __init__(self, at_s: float, ego_type: str, ego_id: str = EGO_ID) -> None:
        self.at_s = at_s
        self.ego_type = ego_type
        self.ego_id = ego_id
        self.entered_s: float | None = None

    def before_ego(self, run: Run, time_s: float) -> None:
        if self.entered_s is not None or time_s < self.at_s - 1e-9 or run.sumo is None:
            return
        if not run.sumo.has_vehicle(SLOT_ID):
            raise RuntimeError(f"the ego's slot car {SLOT_ID!r} left before the warm-up ended")
        run.sumo.replace_vehicle(SLOT_ID, self.ego_id, EGO_ROUTE, self.ego_type)
        self.entered_s = time_s


# -- forced lane changes ---------------------------------------------------------------------
@dataclass
class ForcedLaneChanges(Actor):
    """Forced two-lane changes of human drivers around the ego (module docstring).

    ``events`` lists the changes started; ``cut_ins_unavailable`` counts events drawn as
    cut-ins that became ordinary changes because no hidden vehicle could cut in.
    """

    cfg: LaneChangeConfig
    seed: int
    step_s: float
    events: list[dict[str, Any]] = field(default_factory=list)
    cut_ins_unavailable: int = 0

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._forced: set[str] = set()
        self._rate_per_s = self.cfg.rate_per_veh_h / 3600.0

    def act(self, run: Run, r: StepRecord) -> None:
        if self._rate_per_s == 0 or not len(r.around):
            return
        road, line, sumo = run.road, run.centerline, run.sumo
        if road is None or line is None or sumo is None or road.lane_count < 3:
            return
        a = r.around
        s, d = r.around_s_m, r.around_d_m
        n_lanes = road.lane_count
        # np.minimum(np.maximum()) is np.clip for integers, without its Python-level overhead
        lane = np.minimum(
            np.maximum(np.floor((d - road.y_lower_m) / road.lane_width_m).astype(int), 0),
            n_lanes - 1,
        )
        centre = road.y_lower_m + (lane + 0.5) * road.lane_width_m
        ds = s - r.s_m
        steady = (np.abs(d - centre) < STEADY_OFFSET_M) & (
            np.abs(a.lat_speed_mps) < STEADY_LAT_SPEED_MPS
        )
        in_zone = (ds >= -self.cfg.zone_behind_m) & (ds <= self.cfg.zone_ahead_m)
        fresh = np.array([vid not in self._forced for vid in a.ids], bool)
        movers = in_zone & steady & fresh
        if not movers.any():
            return
        clear = self._clear_targets(s, lane, a.length_m, r, n_lanes, np.flatnonzero(movers))
        candidates = np.flatnonzero(clear.any(axis=1))
        if not len(candidates):
            return
        p_event = -math.expm1(-self._rate_per_s * len(candidates) * self.step_s)
        if self._rng.random() >= p_event:
            return
        kind, choice, target = "lane_change", -1, -1
        if self._rng.random() < self.cfg.cut_in_share:
            gap = ds - 0.5 * (a.length_m + r.ego_box[2])
            ego_lane = r.lane_index
            hidden = (
                (r.perception.labels == Label.OCCLUDED)
                & (np.abs(lane - ego_lane) == 2)
                & (gap >= self.cfg.cut_in_min_gap_m)
                & (gap <= self.cfg.cut_in_max_gap_m)
                & clear[:, ego_lane]
            )
            idx = np.flatnonzero(hidden)
            if len(idx):
                kind, choice, target = "cut_in", int(idx[self._rng.integers(len(idx))]), ego_lane
            else:
                self.cut_ins_unavailable += 1
        if choice < 0:
            choice = int(candidates[self._rng.integers(len(candidates))])
            targets = np.flatnonzero(clear[choice])
            target = int(targets[self._rng.integers(len(targets))])
        speed = float(self.cfg.lateral_speed_mps.sample(self._rng, 1)[0])
        vid = a.ids[choice]
        self._forced.add(vid)
        sumo.start_lane_change(vid, target, speed)
        self.events.append(
            {
                "time_s": round(r.time_s, 6),
                "vehicle": vid,
                "kind": kind,
                "from_lane": int(lane[choice]),
                "to_lane": target,
                "lateral_speed_mps": round(speed, 6),
                "ahead_of_ego_m": round(float(ds[choice]), 3),
            }
        )

    def _clear_targets(
        self,
        s: np.ndarray,
        lane: np.ndarray,
        length_m: np.ndarray,
        r: StepRecord,
        n_lanes: int,
        rows: np.ndarray,
    ) -> np.ndarray:
        """(N, lanes) bool: a two-lane change of vehicle i (one of ``rows``, the others are
        False) to that lane finds every lane it enters free for ``clearance_m`` around it
        (bumper to bumper, the ego included)."""
        n = len(s)
        s_r, len_r, lane_r = s[rows], length_m[rows], lane[rows]
        gap = np.abs(s_r[:, None] - s[None, :]) - 0.5 * (len_r[:, None] + length_m[None, :])
        near = gap < self.cfg.clearance_m
        mine = np.arange(len(rows))
        near[mine, rows] = False  # a vehicle does not block itself
        blocked = np.zeros((len(rows), n_lanes), bool)
        for ln in range(n_lanes):
            blocked[:, ln] = np.any(near & (lane[None, :] == ln), axis=1)
        ego_gap = np.abs(s_r - r.s_m) - 0.5 * (len_r + r.ego_box[2])
        blocked[:, r.lane_index] |= ego_gap < self.cfg.clearance_m
        clear = np.zeros((n, n_lanes), bool)
        for step in (-2, 2):
            target = lane_r + step
            ok = (target >= 0) & (target < n_lanes)
            mid = np.minimum(np.maximum(lane_r + step // 2, 0), n_lanes - 1)
            tgt = np.minimum(np.maximum(target, 0), n_lanes - 1)
            ok &= ~blocked[mine, mid] & ~blocked[mine, tgt]
            clear[rows[ok], tgt[ok]] = True
        return clear
